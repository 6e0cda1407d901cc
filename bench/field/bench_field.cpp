// Throughput of the field synthesis: IGRF-14 (degree 13) and WMM2025 (degree 12) over many
// points, through the vectorised ECEF and geodetic APIs. Points per second per core are reported
// as items_per_second (single thread).
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "magcal/field/magnetic_model.h"
#include "magcal/field/reference.h"
#include "magcal/geo/wgs84.h"

namespace {

constexpr int kPoints = 100000;

struct Track {
  Eigen::VectorXd year, lat, lon, h;
  Eigen::Matrix3Xd r;
  explicit Track(double start_year)
      : year(kPoints), lat(kPoints), lon(kPoints), h(kPoints), r(3, kPoints) {
    for (int i = 0; i < kPoints; ++i) {
      // A LEO-like sweep: all latitudes and longitudes, 400-800 km, a new date at every point.
      year[i] = start_year + 1e-6 * i;
      lat[i] = std::asin(std::sin(0.001 * i)) * 0.99;
      lon[i] = std::remainder(0.0137 * i, 2 * std::numbers::pi);
      h[i] = 400.0 + 400.0 * (0.5 + 0.5 * std::sin(0.0003 * i));
      r.col(i) = magcal::geo::GeodeticToEcef({lat[i], lon[i], h[i]});
    }
  }
};

void BM_Igrf13Ecef(benchmark::State& state) {
  const auto model = magcal::field::MagneticModel::Builtin("igrf14");
  const Track t(2012.0);
  for (auto _ : state) {
    Eigen::Matrix3Xd b = model.FieldEcefMany(t.year, t.r);
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}
BENCHMARK(BM_Igrf13Ecef)->Unit(benchmark::kMillisecond);

void BM_Igrf13Geodetic(benchmark::State& state) {
  const auto model = magcal::field::MagneticModel::Builtin("igrf14");
  const Track t(2012.0);
  for (auto _ : state) {
    Eigen::Matrix3Xd b = model.FieldNedMany(t.year, t.lat, t.lon, t.h);
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}
BENCHMARK(BM_Igrf13Geodetic)->Unit(benchmark::kMillisecond);

void BM_Wmm12Geodetic(benchmark::State& state) {
  const auto model = magcal::field::MagneticModel::Builtin("wmm2025");
  const Track t(2026.0);
  for (auto _ : state) {
    Eigen::Matrix3Xd b = model.FieldNedMany(t.year, t.lat, t.lon, t.h);
    benchmark::DoNotOptimize(b.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}
BENCHMARK(BM_Wmm12Geodetic)->Unit(benchmark::kMillisecond);

void BM_IgrfEvaluateOnePointWithSv(benchmark::State& state) {
  const auto model = magcal::field::MagneticModel::Builtin("igrf14");
  double lat = 0.1;
  for (auto _ : state) {
    const auto e = model.Evaluate(2020.5, {lat, 1.0, 500.0});
    benchmark::DoNotOptimize(e);
    lat = lat > 1.5 ? -1.5 : lat + 1e-3;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IgrfEvaluateOnePointWithSv);

}  // namespace
