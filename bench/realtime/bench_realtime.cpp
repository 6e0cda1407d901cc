// Corrector samples per second and EKF updates per second on a simulated RAX-like pass.
//   ./build/bench/bench_realtime
#include <benchmark/benchmark.h>

#include "magcal/realtime/corrector.h"
#include "magcal/realtime/recursive_estimator.h"
#include "magcal/sim/simulator.h"

namespace {

const magcal::sim::SimulatedPass& Pass() {
  static const magcal::sim::SimulatedPass pass = [] {
    magcal::sim::PassConfig cfg;
    cfg.duration_s = 9000;
    return magcal::sim::SimulatePass(cfg);
  }();
  return pass;
}

void BM_CorrectorK4(benchmark::State& state) {
  const auto& pass = Pass();
  const magcal::Corrector corrector(pass.truth, pass.data.aux_names);
  const double* raw = pass.data.raw_nT.data();
  const double* aux = pass.data.aux.data();
  const Eigen::Index n = pass.data.size();
  double out[3];
  Eigen::Index i = 0;
  for (auto _ : state) {
    corrector.Correct(raw + 3 * i, aux + 4 * i, out);
    benchmark::DoNotOptimize(out);
    if (++i == n) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CorrectorK4);

// EKF with K channels taken from the pass's four (K = 0: the constant model).
void BM_EkfUpdate(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  const int iterations = static_cast<int>(state.range(1));
  const auto& pass = Pass();
  magcal::RecursiveEstimatorOptions options;
  options.sensor_noise_nT = pass.noise_floor_nT;
  options.iterations = iterations;
  magcal::RecursivePrior prior = magcal::RecursivePrior::Default(k, 1000.0, 500.0);
  prior.model.bias_nT = pass.truth.bias_nT;
  const Eigen::Index n = pass.data.size();
  Eigen::MatrixXd aux = Eigen::MatrixXd::Zero(std::max(k, 1), n);
  for (int c = 0; c < k; ++c) aux.row(c) = pass.data.aux.row(c % 4);
  magcal::RecursiveEstimator ekf(prior, options);
  Eigen::Index i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ekf.Update(pass.data.raw_nT.data() + 3 * i,
                                        aux.data() + aux.rows() * i, pass.data.ref_nT[i], 1.0));
    if (++i == n) {
      i = 0;
      state.PauseTiming();
      ekf = magcal::RecursiveEstimator(prior, options);  // keep the filter in its working regime
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EkfUpdate)
    ->ArgNames({"K", "iter"})
    ->Args({0, 1})
    ->Args({4, 1})
    ->Args({8, 1})
    ->Args({4, 3})
    ->Args({12, 1});

}  // namespace
