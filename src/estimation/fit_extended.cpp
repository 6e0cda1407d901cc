// The fit with the extended model (prior values, held groups, fixed parameters, model terms) on
// an in-memory data set: closed-form or profiled start, Levenberg–Marquardt, covariance of the
// fitted part, diagnostics. The plain model runs through the partial-sum driver (calibrate.cpp).
#include "fit_extended.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "closed_form_detail.h"
#include "diagnostics.h"
#include "fit_common.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/statistics.h"
#include "magcal/estimation/closed_form.h"
#include "magcal/estimation/magnitude_residual.h"
#include "normal_equations.h"
#include "parameters.h"
#include "refine.h"
#include "start.h"
#include "term_diagnostics.h"
#include "terms.h"

namespace magcal {
namespace estimation_detail {
namespace {

/// Mean |raw| (nT) over the selection: the uncalibrated reference of an unknown constant field.
double MeanRawNorm(const DatasetView& data, const SampleSelection& sel, Eigen::Index n_used) {
  double mean_raw_norm = 0.0;
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (sel.Uses(i)) mean_raw_norm += data.raw_nT.col(i).norm();
  }
  return mean_raw_norm / static_cast<double>(std::max<Eigen::Index>(1, n_used));
}

/// Levenberg–Marquardt from `ext` with the loss scale chosen (when automatic) from the start's
/// residuals and, once, re-estimated from the refined residuals (RefineWithLossScale).
LmOutcome RefineExtended(Problem* problem, const Eigen::VectorXd& ext, const FitOptions& opt) {
  const DatasetView& data = *problem->data;
  const ExtLayout layout{NumParameters(data.num_channels())};
  return RefineWithLossScale<LmOutcome>(
      opt, ext,
      [&](const Eigen::VectorXd& x) {
        return RobustSigma(SensorModel::Unpack(x.head(layout.np)), x[layout.np], data,
                           problem->selection, problem->unknown_reference, problem->terms,
                           TermValues::FromExt(x, layout));
      },
      [&](double scale) { problem->loss_scale_nT = scale; },
      [&](const Eigen::VectorXd& x) { return Refine(*problem, x, opt); });
}

/// Sums of one pass over the selected samples at the final model.
struct PassStats {
  double ss_all = 0, ss_in = 0, ss_before = 0, ref_ss = 0;
  Eigen::Index n_in = 0;
  std::vector<Eigen::Index> outliers;
  CoverageAccumulator coverage;
};

/// One pass over the selected samples at the final model, split over the threads like the normal
/// equations: residual sums, outliers beyond `outlier_limit`, and the direction coverage.
PassStats ResidualPass(const DatasetView& data, const SampleSelection& sel, const FitResult& res,
                       const TermSetup& terms, bool unknown_ref, double mean_raw_norm,
                       double outlier_limit, int num_threads) {
  TermValues values;
  values.time_shift_s = res.time_shift_s;
  values.temperature_scale_per_degC = res.temperature_scale_per_degC;
  const TermResidual final_res(res.model, terms, values, data);
  // Coverage on a deterministic subsample (the direction histogram needs no more).
  const Eigen::Index coverage_stride = std::max<Eigen::Index>(1, data.size() / kRobustSigmaSamples);
  auto run = [&](Eigen::Index begin, Eigen::Index end, PassStats* st) {
    for (Eigen::Index i = begin; i < end; ++i) {
      if (!sel.Uses(i)) continue;
      const double ref = unknown_ref ? res.reference_nT : data.ref_nT[i];
      Eigen::Vector3d corrected;
      const bool cover = i % coverage_stride == 0;
      const double r = final_res.Evaluate(i, ref, cover ? &corrected : nullptr);
      const double before = data.raw_nT.col(i).norm() - (unknown_ref ? mean_raw_norm : ref);
      st->ss_before += before * before;
      st->ref_ss += ref * ref;
      if (!std::isfinite(r)) continue;
      st->ss_all += r * r;
      if (std::abs(r) > outlier_limit && outlier_limit > 0) {
        st->outliers.push_back(i);
      } else {
        st->ss_in += r * r;
        ++st->n_in;
      }
      if (cover) st->coverage.Add(corrected);
    }
  };
  const Eigen::Index n_all = data.size();
  const int n_threads = static_cast<int>(
      std::max<Eigen::Index>(1, std::min<Eigen::Index>(num_threads, n_all / 4096 + 1)));
  std::vector<PassStats> parts(static_cast<std::size_t>(n_threads));
  if (n_threads == 1) {
    run(0, n_all, &parts[0]);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < n_threads; ++t) {
      pool.emplace_back(run, n_all * t / n_threads, n_all * (t + 1) / n_threads,
                        &parts[static_cast<std::size_t>(t)]);
    }
    for (auto& th : pool) th.join();
  }
  PassStats total;
  for (const PassStats& st : parts) {  // in sample order: the outlier list stays sorted
    total.ss_all += st.ss_all;
    total.ss_in += st.ss_in;
    total.ss_before += st.ss_before;
    total.ref_ss += st.ref_ss;
    total.n_in += st.n_in;
    total.outliers.insert(total.outliers.end(), st.outliers.begin(), st.outliers.end());
    total.coverage.Merge(st.coverage);
  }
  return total;
}

/// Residual statistics of the final model: RMSEs, BIC, outliers; returns the pass's coverage and
/// the RMS reference magnitude (nT) through the out-parameters.
void FillResidualStatistics(const DatasetView& data, const SampleSelection& sel,
                            const FitOptions& opt, const TermSetup& terms, int p,
                            double mean_raw_norm, double* outlier_limit,
                            DirectionCoverage* coverage, double* field_rms_nT, FitResult* res) {
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  TermValues values;
  values.time_shift_s = res->time_shift_s;
  values.temperature_scale_per_degC = res->temperature_scale_per_degC;
  const double robust_sigma =
      RobustSigma(res->model, res->reference_nT, data, sel, unknown_ref, terms, values);
  *outlier_limit = opt.outlier_threshold_sigma * robust_sigma;
  PassStats st = ResidualPass(data, sel, *res, terms, unknown_ref, mean_raw_norm, *outlier_limit,
                              opt.num_threads);
  res->outliers = std::move(st.outliers);
  const double nn = static_cast<double>(std::max<Eigen::Index>(1, res->num_samples));
  res->rmse_all_nT = std::sqrt(st.ss_all / nn);
  res->rmse_after_nT =
      std::sqrt(st.ss_in / static_cast<double>(std::max<Eigen::Index>(1, st.n_in)));
  res->rmse_before_nT = std::sqrt(st.ss_before / nn);
  res->bic = Bic(st.ss_all, nn, p);
  *field_rms_nT = std::sqrt(st.ref_ss / nn);
  *coverage = st.coverage.Result();
}

}  // namespace

bool UsesExtendedModel(const FitOptions& o) {
  return o.prior.has_value() || o.hold.Any() || !o.fixed.empty() || UsesModelTerms(o);
}

bool UsesModelTerms(const FitOptions& o) {
  return o.estimate_time_shift || o.estimate_temperature_scale;
}

FitResult FitExtended(const DatasetView& data, const FitOptions& opt, const SampleSelection& sel) {
  const auto t0 = std::chrono::steady_clock::now();
  const int k = data.num_channels();
  const int np = NumParameters(k);
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  const ParameterPlan plan = MakePlan(data, opt, sel);
  const std::vector<int>& free = plan.free;
  const int p = static_cast<int>(free.size());
  FitResult res = InitResult(data.aux_names, opt, free);
  auto finish = [&](FitStatus status, const std::string& message) {
    res.summary.status = status;
    if (!message.empty()) res.summary.message = message;
    res.summary.time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };
  Eigen::Index n_used = 0;
  for (Eigen::Index i = 0; i < data.size(); ++i) n_used += sel.Uses(i) ? 1 : 0;
  res.num_samples = n_used;
  if (plan.terms.temperature()) {
    res.temperature_channel = opt.temperature_channel;
    res.temperature_reference_degC = plan.terms.temperature_reference_degC;
  }

  const ChannelStats stats = ComputeChannelStats(data, sel);
  CheckDataBeforeFit(data.aux_names, opt, plan, n_used, stats, &res);
  if (res.HasErrors()) return finish(FitStatus::kRefused, "the data cannot support the model");

  const double mean_raw_norm = MeanRawNorm(data, sel, n_used);
  const Eigen::VectorXd ext = MakeStart(data, opt, sel, plan, mean_raw_norm, &res);

  Problem problem;
  problem.data = &data;
  problem.free = free;
  problem.unknown_reference = unknown_ref;
  problem.loss = opt.loss;
  problem.selection = sel;
  problem.num_threads = opt.num_threads;
  problem.terms = plan.terms;
  const LmOutcome lm = RefineExtended(&problem, ext, opt);
  res.summary = lm.summary;
  res.model = SensorModel::Unpack(lm.x.head(np));
  if (unknown_ref) res.reference_nT = lm.x[np];
  const TermValues values = TermValues::FromExt(lm.x, plan.layout);
  res.time_shift_s = values.time_shift_s;
  res.temperature_scale_per_degC = values.temperature_scale_per_degC;
  ReportRefinement(lm.summary, lm.reflected_steps, opt, &res);
  if (lm.summary.status == FitStatus::kFailed) return finish(FitStatus::kFailed, "");

  const double condition = FillCovariance(lm.normal.jtj, lm.normal.sum_weight,
                                          lm.normal.sum_weighted_r2, free, np, &res);
  double outlier_limit = 0.0, field_rms_nT = 0.0;
  DirectionCoverage coverage;
  FillResidualStatistics(data, sel, opt, plan.terms, p, mean_raw_norm, &outlier_limit, &coverage,
                         &field_rms_nT, &res);
  CheckCoverage(coverage, &res.diagnostics);
  DiagnoseFit(opt, free, np, condition, lm.x, stats, field_rms_nT, outlier_limit, false, &res);
  DiagnoseTerms(data, sel, opt, plan, &res);
  if (res.HasErrors()) {
    return finish(
        FitStatus::kRefused,
        "refused: the data cannot support the model (see diagnostics); " + lm.summary.message);
  }
  return finish(lm.summary.status, "");
}

}  // namespace estimation_detail
}  // namespace magcal
