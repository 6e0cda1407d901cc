// SGP4 throughput: propagations per second on one core (items_per_second).
//   cmake --build build --target bench_orbit && ./build/bench/bench_orbit
#include <benchmark/benchmark.h>

#include "magcal/orbit/frames.h"
#include "magcal/orbit/sgp4.h"

namespace {

using magcal::orbit::Sgp4;
using magcal::orbit::Tle;

// Near-earth, normal drag (verification set, DELTA 1 DEB).
const Tle& NearEarth() {
  static const Tle t =
      Tle::Parse("1 06251U 62025E   06176.82412014  .00008885  00000-0  12808-3 0  3985",
                 "2 06251  58.0579  54.0425 0030035 139.1568 221.1854 15.56387291  6774");
  return t;
}
// Deep space, 12-hour resonant (MOLNIYA 2-14).
const Tle& DeepSpace() {
  static const Tle t =
      Tle::Parse("1 08195U 75081A   06176.33215444  .00000099  00000-0  11873-3 0   813",
                 "2 08195  64.1586 279.0717 6877146 264.7651  20.2257  2.00491383225656");
  return t;
}

void Propagate(benchmark::State& state, const Tle& tle, double span_min) {
  const Sgp4 sgp4(tle);
  double t = 0.0;
  const double dt = 0.1 / 60.0;  // 10 Hz telemetry
  for (auto _ : state) {
    benchmark::DoNotOptimize(sgp4.Propagate(t));
    t += dt;
    if (t > span_min) t = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Sgp4NearEarth(benchmark::State& state) { Propagate(state, NearEarth(), 1440.0); }
BENCHMARK(BM_Sgp4NearEarth);

// Resonant deep space within a day of the epoch (the integrator restarts from the epoch on each
// call, so the cost grows by one step per 720 minutes from the epoch).
void BM_Sdp4ResonantWithinADay(benchmark::State& state) { Propagate(state, DeepSpace(), 1440.0); }
BENCHMARK(BM_Sdp4ResonantWithinADay);

void BM_TemeToEcef(benchmark::State& state) {
  const Sgp4 sgp4(NearEarth());
  const magcal::orbit::Sgp4Result s = sgp4.Propagate(100.0);
  magcal::JulianDate jd{2453912.5, 0.25};
  Eigen::Vector3d r, v;
  for (auto _ : state) {
    magcal::orbit::TemeToEcef(jd, s.r_teme_km, s.v_teme_km_s, &r, &v);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(v);
    jd.fraction += 1e-6;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TemeToEcef);

}  // namespace
