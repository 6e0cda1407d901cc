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
#include "magcal/core/error.h"
#include "magcal/core/format.h"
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

/// The result before fitting: identity model, zero covariance, the estimated flags of `free`.
FitResult InitResult(const DatasetView& data, const FitOptions& opt, const std::vector<int>& free) {
  const int np = NumParameters(data.num_channels());
  FitResult res;
  res.level = opt.level;
  res.reference = opt.reference;
  res.model = SensorModel::Identity(data.num_channels());
  res.channel_names = data.aux_names;
  res.parameter_names = SensorModel::ParameterNames(data.aux_names);
  res.covariance = Eigen::MatrixXd::Zero(np, np);
  res.sigma = Eigen::VectorXd::Zero(np);
  res.correlation = Eigen::MatrixXd::Identity(np, np);
  res.estimated.assign(static_cast<std::size_t>(np), false);
  for (int j : free) {
    if (j < np) res.estimated[static_cast<std::size_t>(j)] = true;
  }
  return res;
}

/// Checks on the data before fitting: enough samples for the refinement and the linear start,
/// channels excited and not collinear (when S is estimated).
void CheckDataBeforeFit(const DatasetView& data, const FitOptions& opt, const ParameterPlan& plan,
                        Eigen::Index n_used, const ChannelStats& stats, FitResult* res) {
  const int p = static_cast<int>(plan.free.size());
  namespace th = diagnostic_thresholds;
  const int k = data.num_channels();
  const bool with_s = opt.level == ModelLevel::kFull && k > 0;
  const int linear_unknowns = (opt.level == ModelLevel::kBias        ? 4
                               : opt.level == ModelLevel::kBiasScale ? 6
                                                                     : 9) +
                              (with_s ? 4 * k + k * (k + 1) / 2 : 0) + 1;
  const int needed = std::max(p, opt.start_from_identity ? 0 : linear_unknowns);
  if (n_used < needed) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kError, "too_few_samples",
        std::to_string(n_used) + " samples cannot determine the " + std::to_string(p) +
            " parameters of the '" + std::string(ToString(opt.level)) + "' model (need at least " +
            std::to_string(needed) + "): use more data or a lower model level",
        static_cast<double>(n_used), needed));
  } else if (n_used < th::kSamplesPerParameterWarn * p) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "too_few_samples",
        "only " + std::to_string(n_used) + " samples for " + std::to_string(p) +
            " parameters: the uncertainties will be large and the diagnostics unreliable",
        static_cast<double>(n_used), th::kSamplesPerParameterWarn * p));
  }
  bool s_free = false;
  for (int j = param::kFirstS; j < NumParameters(k); ++j) s_free = s_free || plan.IsFree(j);
  if (with_s && s_free) CheckChannels(stats, data.aux_names, &res->diagnostics);
}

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

/// Diagnostics of the refinement itself: rejected steps, failure, iteration limit.
void ReportRefinement(const LmOutcome& lm, const FitOptions& opt, FitResult* res) {
  if (lm.reflected_steps > 0) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kInfo, "reflected_step",
        std::to_string(lm.reflected_steps) +
            " trial steps would have made a scale factor non-positive (a reflected axis) or an "
            "angle reach 90° and were rejected",
        lm.reflected_steps, 0.0));
  }
  if (lm.summary.status == FitStatus::kFailed) {
    res->diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kError, "convergence",
                                              "the refinement failed: " + lm.summary.message, 0.0,
                                              0.0));
  }
  if (lm.summary.status == FitStatus::kMaxIterations) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "convergence",
        "the refinement stopped at max_iterations (" + std::to_string(opt.max_iterations) +
            ") before meeting a tolerance: raise max_iterations, or check the data",
        opt.max_iterations, opt.max_iterations));
  }
}

/// Covariance σ²·(JᵀWJ)⁻¹ of the free parameters (pseudo-inverse after scaling to unit diagonal),
/// scattered into the result's packed covariance, σ and correlation. Returns the condition number
/// of the scaled normal matrix.
double FillCovariance(const NormalEquations& ne, const std::vector<int>& free, int np,
                      FitResult* res) {
  const int p = static_cast<int>(free.size());
  double condition = 0.0;
  const Eigen::MatrixXd cov_free =
      FreeCovariance(ne.jtj, ne.sum_weight, ne.sum_weighted_r2, &condition);
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < p; ++j) {
      const int fi = free[static_cast<std::size_t>(i)], fj = free[static_cast<std::size_t>(j)];
      if (fi < np && fj < np) res->covariance(fi, fj) = cov_free(i, j);
    }
    const int fi = free[static_cast<std::size_t>(i)];
    const double sd = std::sqrt(std::max(0.0, cov_free(i, i)));
    const ExtLayout layout{np};
    if (fi == layout.R()) res->reference_sigma_nT = sd;
    if (fi == layout.Tau()) res->time_shift_sigma_s = sd;
    if (fi >= layout.K(0) && fi <= layout.K(2)) {
      res->temperature_scale_sigma_per_degC[fi - layout.K(0)] = sd;
    }
  }
  for (int j = 0; j < np; ++j) res->sigma[j] = std::sqrt(std::max(0.0, res->covariance(j, j)));
  for (int i = 0; i < np; ++i) {
    for (int j = 0; j < np; ++j) {
      if (i != j && res->sigma[i] > 0 && res->sigma[j] > 0) {
        res->correlation(i, j) = res->covariance(i, j) / (res->sigma[i] * res->sigma[j]);
      }
    }
  }
  return condition;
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
  res->bic = nn * std::log(std::max(st.ss_all, 1e-300) / nn) + p * std::log(nn);
  *field_rms_nT = std::sqrt(st.ref_ss / nn);
  *coverage = st.coverage.Result();
}

/// Diagnostics after the fit: conditioning, unsupported parameters, no improvement, outliers.
void DiagnoseFit(const FitOptions& opt, const std::vector<int>& free, int np, double condition,
                 const Eigen::VectorXd& ext, const ChannelStats& stats, double field_rms_nT,
                 double outlier_limit, FitResult* res) {
  namespace th = diagnostic_thresholds;
  if (condition > th::kConditionWarn) {
    const bool error = condition > th::kConditionError;
    res->diagnostics.push_back(MakeDiagnostic(
        error ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning, "conditioning",
        "the normal matrix is " + std::string(error ? "numerically singular" : "ill conditioned") +
            " (condition number " + FormatSignificant(condition) +
            " after diagonal scaling): some parameters are nearly indistinguishable; use a lower "
            "model level, fewer channels, or data with more varied orientations and currents",
        condition, error ? th::kConditionError : th::kConditionWarn));
  }
  for (int j : free) {
    if (j >= np) continue;
    const double sig = res->sigma[j];
    const double value = ext[j];
    // The field change a 1σ error of the parameter causes (nT): scale and angles act on |B|,
    // S on the channel's spread.
    double effect = sig;
    if (j < param::kBiasX) effect = sig * field_rms_nT;
    if (j >= param::kFirstS) effect = sig * stats.rms[(j - param::kFirstS) / 3];
    if (sig > std::abs(value) && effect > res->rmse_after_nT) {
      res->diagnostics.push_back(MakeDiagnostic(
          DiagnosticSeverity::kWarning, "unsupported_parameter",
          "parameter " + res->parameter_names[static_cast<std::size_t>(j)] + " = " +
              FormatSignificant(value) + " has a 1-sigma of " + FormatSignificant(sig) +
              ", larger than itself: the data cannot support it; use a lower model level or "
              "data that excite it",
          sig, std::abs(value)));
    }
  }
  if (!(res->rmse_after_nT < th::kNoImprovementRatio * res->rmse_before_nT)) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "no_improvement",
        "the calibration does not improve the magnitude residual (RMSE " +
            FormatSignificant(res->rmse_before_nT) + " nT -> " +
            FormatSignificant(res->rmse_after_nT) +
            " nT): the sensor may already be calibrated, or the reference magnitude is wrong",
        res->rmse_after_nT / std::max(res->rmse_before_nT, 1e-300), th::kNoImprovementRatio));
  }
  if (!res->outliers.empty()) {
    const double nn = static_cast<double>(std::max<Eigen::Index>(1, res->num_samples));
    const double frac = static_cast<double>(res->outliers.size()) / nn;
    res->diagnostics.push_back(MakeDiagnostic(
        frac > th::kOutlierFractionWarn ? DiagnosticSeverity::kWarning : DiagnosticSeverity::kInfo,
        "outliers",
        std::to_string(res->outliers.size()) + " samples (" + FormatSignificant(100 * frac) +
            " %) have residuals beyond " + FormatSignificant(opt.outlier_threshold_sigma) +
            " robust sigma (" + FormatSignificant(outlier_limit) + " nT)" +
            (opt.loss == LossFunction::kSquared ? ": consider --loss huber or cauchy" : ""),
        frac, th::kOutlierFractionWarn));
  }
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
  FitResult res = InitResult(data, opt, free);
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
  CheckDataBeforeFit(data, opt, plan, n_used, stats, &res);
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
  ReportRefinement(lm, opt, &res);
  if (lm.summary.status == FitStatus::kFailed) return finish(FitStatus::kFailed, "");

  const double condition = FillCovariance(lm.normal, free, np, &res);
  double outlier_limit = 0.0, field_rms_nT = 0.0;
  DirectionCoverage coverage;
  FillResidualStatistics(data, sel, opt, plan.terms, p, mean_raw_norm, &outlier_limit, &coverage,
                         &field_rms_nT, &res);
  CheckCoverage(coverage, &res.diagnostics);
  DiagnoseFit(opt, free, np, condition, lm.x, stats, field_rms_nT, outlier_limit, &res);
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
