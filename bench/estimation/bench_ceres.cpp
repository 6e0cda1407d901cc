// The same 21-parameter fit solved by Ceres Solver, against magcal's own LM, on the same data and
// from the same closed-form start. Bench-only: it measures which solver the library should use.
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/closed_form.h"
#include "magcal/estimation/magnitude_residual.h"
#include "synthetic_data.h"

namespace {

using magcal::Dataset;

/// One sample's residual over the packed 9 + 3K vector, analytic Jacobian from magcal's
/// MagnitudeResidual (so both solvers evaluate the same derivatives).
class SampleCost : public ceres::CostFunction {
 public:
  SampleCost(const Dataset* d, Eigen::Index i) : d_(d), i_(i) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(magcal::NumParameters(d->num_channels()));
  }
  bool Evaluate(double const* const* params, double* residuals, double** jacobians) const override {
    const int np = magcal::NumParameters(d_->num_channels());
    const magcal::SensorModel m =
        magcal::SensorModel::Unpack(Eigen::Map<const Eigen::VectorXd>(params[0], np));
    const magcal::MagnitudeResidual r(m);
    residuals[0] = r.Evaluate(d_->raw_nT.col(i_).data(),
                              d_->num_channels() > 0 ? d_->aux.col(i_).data() : nullptr,
                              d_->ref_nT[i_], jacobians ? jacobians[0] : nullptr);
    return std::isfinite(residuals[0]);
  }

 private:
  const Dataset* d_;
  Eigen::Index i_;
};

void BM_CeresFit(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const Dataset data = magcal::bench::SyntheticData(n, 4);
  double final_cost = 0;
  for (auto _ : state) {
    const magcal::ClosedFormResult start =
        magcal::ClosedFormStart(data, magcal::ModelLevel::kFull, magcal::ReferenceMode::kGiven);
    Eigen::VectorXd p = start.model.Pack();
    ceres::Problem problem;
    for (Eigen::Index i = 0; i < n; ++i) {
      problem.AddResidualBlock(new SampleCost(&data, i), nullptr, p.data());
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.num_threads = static_cast<int>(state.range(1));
    options.function_tolerance = 1e-12;
    options.parameter_tolerance = 1e-10;
    options.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    final_cost = summary.final_cost;
    benchmark::DoNotOptimize(p.data());
  }
  state.counters["final_cost"] = final_cost;
}
BENCHMARK(BM_CeresFit)
    ->ArgNames({"N", "threads"})
    ->Args({86400, 1})
    ->Args({86400, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_MagcalFit(benchmark::State& state) {
  const auto n = static_cast<Eigen::Index>(state.range(0));
  const Dataset data = magcal::bench::SyntheticData(n, 4);
  magcal::FitOptions o;
  o.num_threads = static_cast<int>(state.range(1));
  double final_cost = 0;
  for (auto _ : state) {
    const magcal::FitResult fit = magcal::Calibrate(data, o);
    final_cost = fit.summary.final_cost;
    benchmark::ClobberMemory();
  }
  state.counters["final_cost"] = final_cost;
}
BENCHMARK(BM_MagcalFit)
    ->ArgNames({"N", "threads"})
    ->Args({86400, 1})
    ->Args({86400, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
