// Whole-fit benchmarks: closed-form start + Levenberg–Marquardt + covariance + diagnostics.
#include <benchmark/benchmark.h>

#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/closed_form.h"
#include "magcal/sim/simulator.h"
#include "synthetic_data.h"

namespace {

using magcal::Calibrate;
using magcal::Dataset;
using magcal::FitOptions;

/// A simulated RAX-like day: 86,400 samples at 1 Hz, K = 4 panel currents (the target).
const Dataset& RaxDay() {
  static const Dataset data = [] {
    magcal::sim::PassConfig cfg;
    cfg.duration_s = 86400.0;
    return magcal::sim::SimulatePass(cfg).data;
  }();
  return data;
}

void BM_CalibrateRaxDay(benchmark::State& state) {
  const Dataset& data = RaxDay();
  FitOptions o;
  o.num_threads = static_cast<int>(state.range(0));
  double rmse = 0;
  for (auto _ : state) {
    const magcal::FitResult fit = Calibrate(data, o);
    rmse = fit.rmse_after_nT;
    benchmark::ClobberMemory();
  }
  state.counters["N"] = static_cast<double>(data.size());
  state.counters["rmse_nT"] = rmse;
}
BENCHMARK(BM_CalibrateRaxDay)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ClosedFormRaxDay(benchmark::State& state) {
  const Dataset& data = RaxDay();
  for (auto _ : state) {
    auto cf =
        magcal::ClosedFormStart(data, magcal::ModelLevel::kFull, magcal::ReferenceMode::kGiven);
    benchmark::DoNotOptimize(cf.model.a);
  }
}
BENCHMARK(BM_ClosedFormRaxDay)->Unit(benchmark::kMillisecond);

/// Growth with N (K = 4) and with K (N = 10⁵), one thread; K = 64 channels (magnetorquer, panel,
/// battery currents, temperatures) at N = 10⁶ with one and two threads.
void BM_CalibrateSynthetic(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const int k = static_cast<int>(state.range(1));
  const Dataset data = magcal::bench::SyntheticData(n, k);
  FitOptions o;
  o.num_threads = static_cast<int>(state.range(2));
  int iterations = 0;
  for (auto _ : state) {
    const magcal::FitResult fit = Calibrate(data, o);
    iterations = fit.summary.iterations;
    benchmark::DoNotOptimize(fit.rmse_after_nT);
  }
  state.counters["lm_iterations"] = iterations;
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate |
                                                     benchmark::Counter::kInvert);
}
BENCHMARK(BM_CalibrateSynthetic)
    ->ArgNames({"N", "K", "threads"})
    ->Args({10000, 4, 1})
    ->Args({100000, 4, 1})
    ->Args({1000000, 4, 1})
    ->Args({1000000, 4, 2})
    ->Args({100000, 0, 1})
    ->Args({100000, 2, 1})
    ->Args({100000, 8, 1})
    ->Args({100000, 16, 1})
    ->Args({100000, 64, 1})
    ->Args({1000000, 64, 1})
    ->Args({1000000, 64, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
