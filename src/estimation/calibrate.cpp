// Calibrate(): closed-form start, Levenberg–Marquardt refinement, covariance and diagnostics.
#include "magcal/estimation/calibrate.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <stdexcept>
#include <thread>

#include "bias_drift.h"
#include "closed_form_detail.h"
#include "diagnostics.h"
#include "fit_common.h"
#include "fit_extended.h"
#include "fit_from_sums.h"
#include "levenberg_marquardt.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/statistics.h"
#include "magcal/estimation/closed_form.h"
#include "magcal/estimation/magnitude_residual.h"
#include "magcal/estimation/partial_sums.h"
#include "normal_equations.h"
#include "parameters.h"
#include "start.h"
#include "term_diagnostics.h"
#include "terms.h"

namespace magcal {
namespace estimation_detail {
namespace {

/// Samples used for the robust σ (MAD) of the residuals and for the direction coverage: a
/// deterministic stride subsample (1 % precision on σ; the 72 coverage cells need far fewer).
constexpr Eigen::Index kRobustSigmaSamples = 20000;

/// Robust σ = 1.4826·MAD of the residuals at `ext` on a deterministic subsample of the selection
/// (every ⌊N / kRobustSigmaSamples⌋-th sample): a median, so the subsample is gathered and its
/// median taken here, whether the sums come from one chunk or many.
double RobustSigma(const SumFunction& sums, SumRequest req, const Eigen::VectorXd& ext) {
  req.pass = SumPass::kResidualSample;
  req.x = ext;
  req.stride = std::max<Eigen::Index>(1, req.total_samples / kRobustSigmaSamples);
  return magcal::RobustSigma(sums(req).residuals_nT);
}

}  // namespace

FitResult FitImpl(const DatasetView& data, const FitOptions& opt, const SampleSelection& sel) {
  if (UsesModelTerms(opt)) return FitExtended(data, opt, sel);
  const SumFunction sums = [&](const SumRequest& req) {
    return AccumulateValidatedChunk(data, 0, req, opt.num_threads);  // Calibrate validated it
  };
  FitResult res = FitFromSums(sums, data.aux_names, opt, sel);
  // Warnings only: a left-out time shift or temperature scale (the sums do not see neighbours).
  if (res.summary.IsUsable()) DiagnoseTerms(data, sel, opt, MakePlan(data, opt, sel), &res);
  return res;
}

namespace {

/// ChannelStats from the moments of the kData pass (as ComputeChannelStats computes them).
ChannelStats StatsFromMoments(const PartialSums& d) {
  const Eigen::Index k = d.channel_mean.size();
  ChannelStats s;
  s.mean = Eigen::VectorXd::Zero(k);
  s.stddev = Eigen::VectorXd::Zero(k);
  s.rms = Eigen::VectorXd::Zero(k);
  s.correlation = Eigen::MatrixXd::Identity(k, k);
  if (k == 0 || d.count == 0) return s;
  s.mean = d.channel_mean;
  const Eigen::MatrixXd cov = d.channel_comoment / static_cast<double>(d.count);
  for (Eigen::Index c = 0; c < k; ++c) {
    s.stddev[c] = std::sqrt(cov(c, c));
    s.rms[c] = std::sqrt(cov(c, c) + s.mean[c] * s.mean[c]);
  }
  for (Eigen::Index c = 0; c < k; ++c) {
    for (Eigen::Index l = 0; l < k; ++l) {
      if (c == l) continue;
      const double den = s.stddev[c] * s.stddev[l];
      s.correlation(c, l) = den > 0 ? cov(c, l) / den : 0.0;
    }
  }
  return s;
}

/// The rows of the closed-form start's subsample (those ClosedFormOnSelection would use),
/// gathered from the sums as a data set.
Dataset StartRows(const SumFunction& sums, SumRequest req, Eigen::Index n_used,
                  const FitOptions& opt, const std::vector<std::string>& channel_names) {
  const int k = req.num_channels;
  req.pass = SumPass::kStartSample;
  req.stride = ClosedFormStride(n_used, opt.level, k, kClosedFormMaxSamples);
  PartialSums rows = sums(req);
  Dataset sub;
  sub.raw_nT = std::move(rows.sample_raw_nT);
  sub.aux = rows.sample_aux.rows() == k ? std::move(rows.sample_aux)
                                        : Eigen::MatrixXd(k, sub.raw_nT.cols());
  sub.aux_names = channel_names;
  sub.ref_nT = std::move(rows.sample_ref_nT);
  return sub;
}

/// A data set of no samples with the channel names (what MakePlan reads without model terms).
Dataset NamesOnly(const std::vector<std::string>& channel_names) {
  Dataset d;
  d.aux = Eigen::MatrixXd(static_cast<Eigen::Index>(channel_names.size()), 0);
  d.aux_names = channel_names;
  return d;
}

/// The model terms need neighbouring samples or the data in memory: refused here, with why.
void RefuseModelTerms(const FitOptions& opt) {
  if (opt.estimate_time_shift) {
    throw InputError(
        "the time-shift term cannot be fitted from partial sums: the channels enter as u(t - tau),"
        " interpolated from neighbouring samples that cross chunk boundaries; fit it in memory "
        "(Calibrate, magcal.calibrate)");
  }
  if (opt.estimate_temperature_scale) {
    throw InputError(
        "the temperature-scale term cannot be fitted from partial sums yet (its start, residual "
        "passes and the bound on k read the samples in memory); fit it in memory (Calibrate, "
        "magcal.calibrate)");
  }
  if (opt.estimate_bias_drift) {
    throw InputError(
        "the bias-drift term is not fitted from partial sums: add the channel (t - t0)/86400 "
        "(days) to the chunks and fit its S column, or fit in memory (Calibrate, "
        "magcal.calibrate)");
  }
}

/// The start on the rows gathered from the sums: the plain model's closed form (with its
/// warnings), or with held parameters MakeStart's closed form with them taken out of the linear
/// problem; the identity model with start_from_identity. Returns [packed model, R].
Eigen::VectorXd StartFromSums(const SumFunction& sums, const SumRequest& base, Eigen::Index n_used,
                              const FitOptions& opt, const ParameterPlan& plan,
                              const std::vector<std::string>& channel_names, double mean_raw_norm,
                              FitResult* res) {
  const int k = static_cast<int>(channel_names.size());
  const int np = NumParameters(k);
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  Eigen::VectorXd ext = Eigen::VectorXd::Zero(np + 1);
  ext.head(np) = SensorModel::Identity(k).Pack();
  ext[np] = unknown_ref ? mean_raw_norm : 0.0;
  if (UsesExtendedModel(opt)) {
    Eigen::VectorXd start = plan.held_values;
    start.head(np + 1) = ext;
    ApplyHeld(plan, &start);
    if (!opt.start_from_identity) {
      const Dataset rows = StartRows(sums, base, n_used, opt, channel_names);
      start = MakeStart(rows, opt, {}, plan, mean_raw_norm, res);
    }
    return start.head(np + 1);
  }
  if (opt.start_from_identity) return ext;
  const Dataset rows = StartRows(sums, base, n_used, opt, channel_names);
  // Every row once: the subsample's own stride is 1.
  const ClosedFormResult start = ClosedFormOnSelection(rows, opt.level, opt.reference,
                                                       std::max<Eigen::Index>(1, rows.size()), {});
  if (!start.ok) {
    res->diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kWarning, "closed_form_start",
                                              "the closed-form start failed (" + start.message +
                                                  "); refining from the identity model instead",
                                              0.0, 0.0));
    return ext;
  }
  ext.head(np) = start.model.Pack();
  if (unknown_ref) ext[np] = start.reference_nT;
  if (!start.positive_definite) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "closed_form_start",
        "the linear start gave a matrix M that is not positive definite (" + start.message +
            "): the data barely constrain the shape; check coverage and the reference",
        0.0, 0.0));
  }
  return ext;
}

/// The residual statistics of the final model `x` from a kFinal pass: RMSEs, BIC and outliers
/// into `res` (p free parameters); returns the direction coverage, the outlier limit (nT) and
/// the RMS reference magnitude (nT) through the out-parameters.
void FinalStatistics(const SumFunction& sums, const SumRequest& base, const Eigen::VectorXd& x,
                     const FitOptions& opt, double mean_raw_norm, int p, FitResult* res,
                     DirectionCoverage* coverage, double* outlier_limit, double* field_rms_nT) {
  const int np = NumParameters(base.num_channels);
  *outlier_limit = opt.outlier_threshold_sigma * RobustSigma(sums, base, x);
  SumRequest final_req = base;
  final_req.pass = SumPass::kFinal;
  final_req.x = x;
  if (opt.reference != ReferenceMode::kUnknownConstant) final_req.x[np] = 0.0;
  final_req.outlier_limit_nT = *outlier_limit;
  final_req.mean_raw_norm_nT = mean_raw_norm;
  // Coverage on a deterministic subsample (the direction histogram needs no more).
  final_req.stride = std::max<Eigen::Index>(1, base.total_samples / kRobustSigmaSamples);
  PartialSums fin = sums(final_req);
  std::sort(fin.outliers.begin(), fin.outliers.end());
  res->outliers = std::move(fin.outliers);
  *coverage = CoverageAccumulator::FromVector(fin.coverage).Result();
  const double nn = static_cast<double>(std::max<Eigen::Index>(1, res->num_samples));
  res->rmse_all_nT = std::sqrt(fin.ss_all / nn);
  res->rmse_after_nT =
      std::sqrt(fin.ss_inliers / static_cast<double>(std::max<Eigen::Index>(1, fin.num_inliers)));
  res->rmse_before_nT = std::sqrt(fin.ss_before / nn);
  res->bic = Bic(fin.ss_all, nn, p);
  *field_rms_nT = std::sqrt(fin.ref_ss / nn);
}

}  // namespace

FitResult FitFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                      const FitOptions& opt, const SampleSelection& sel) {
  RefuseModelTerms(opt);
  const auto t0 = std::chrono::steady_clock::now();
  const int k = static_cast<int>(channel_names.size());
  const int np = NumParameters(k);
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  // The level's parameters less those held (a prior, held groups, fixed parameters).
  const ParameterPlan plan = MakePlan(NamesOnly(channel_names), opt, {});
  const std::vector<int>& free = plan.free;
  const int p = static_cast<int>(free.size());
  FitResult res = InitResult(channel_names, opt, free);
  auto finish = [&](FitStatus status, const std::string& message) {
    res.summary.status = status;
    if (!message.empty()) res.summary.message = message;
    res.summary.time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  };

  // --- Checks on the data before fitting ------------------------------------------------------
  SumRequest base;
  base.noise_variance_nT2 = opt.noise_variance_nT2;
  base.level = opt.level;
  base.reference = opt.reference;
  base.loss = opt.loss;
  base.num_channels = k;
  base.block_length = sel.block_length;
  base.parity = sel.parity;
  base.pass = SumPass::kData;
  const PartialSums data_sums = sums(base);
  base.total_samples = data_sums.total;
  const Eigen::Index n_used = data_sums.count;
  res.num_samples = n_used;
  const ChannelStats stats = StatsFromMoments(data_sums);
  CheckDataBeforeFit(channel_names, opt, plan, n_used, stats, &res);
  if (res.HasErrors()) return finish(FitStatus::kRefused, "the data cannot support the model");

  // --- Start, refinement ----------------------------------------------------------------------
  const double mean_raw_norm =
      data_sums.sum_raw_norm_nT / static_cast<double>(std::max<Eigen::Index>(1, n_used));
  const Eigen::VectorXd ext =
      StartFromSums(sums, base, n_used, opt, plan, channel_names, mean_raw_norm, &res);
  SumRequest normal_req = base;
  normal_req.pass = SumPass::kNormal;
  normal_req.free = free;
  const auto normal = [&](const Eigen::VectorXd& x) {
    normal_req.x = x;
    return sums(normal_req);
  };
  const LmResult lm = RefineWithLossScale<LmResult>(
      opt, ext, [&](const Eigen::VectorXd& x) { return RobustSigma(sums, base, x); },
      [&](double scale) { normal_req.loss_scale_nT = scale; },
      [&](const Eigen::VectorXd& x) {
        return MinimizeLevenbergMarquardt(normal, x, free, k, unknown_ref, opt);
      });
  res.summary = lm.summary;
  res.model = SensorModel::Unpack(lm.x.head(np));
  if (unknown_ref) res.reference_nT = lm.x[np];
  ReportRefinement(lm.summary, lm.reflected_steps, opt, &res);
  if (lm.summary.status == FitStatus::kFailed) return finish(FitStatus::kFailed, "");

  // --- Covariance, residual statistics, diagnostics after the fit -----------------------------
  const double condition = FillCovariance(lm.normal.jtj, lm.normal.sum_weight,
                                          lm.normal.sum_weighted_r2, free, np, &res);
  DirectionCoverage coverage;
  double outlier_limit = 0.0, field_rms_nT = 0.0;
  FinalStatistics(sums, base, lm.x, opt, mean_raw_norm, p, &res, &coverage, &outlier_limit,
                  &field_rms_nT);
  CheckCoverage(coverage, &res.diagnostics);
  DiagnoseFit(opt, free, np, condition, lm.x, stats, field_rms_nT, outlier_limit, true, &res);
  if (res.HasErrors()) {
    return finish(
        FitStatus::kRefused,
        "refused: the data cannot support the model (see diagnostics); " + lm.summary.message);
  }
  return finish(lm.summary.status, "");
}

double HoldoutRmseFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                           const FitOptions& opt, Eigen::Index num_samples) {
  constexpr int kBlocks = 10;
  const int k = static_cast<int>(channel_names.size());
  const int np = NumParameters(k);
  SampleSelection sel;
  sel.block_length = std::max<Eigen::Index>(1, (num_samples + kBlocks - 1) / kBlocks);
  double ss = 0.0;
  Eigen::Index count = 0;
  for (int parity = 0; parity < 2; ++parity) {
    sel.parity = parity;
    const FitResult fold = FitFromSums(sums, channel_names, opt, sel);
    if (!fold.summary.IsUsable()) return std::numeric_limits<double>::quiet_NaN();
    // Residual sums of the fold's model on the other fold's blocks (no outlier limit: every
    // finite residual counts; the coverage stride skips all but sample 0).
    SumRequest req;
    req.pass = SumPass::kFinal;
    req.noise_variance_nT2 = opt.noise_variance_nT2;
    req.level = opt.level;
    req.reference = opt.reference;
    req.loss = opt.loss;
    req.num_channels = k;
    req.x = Eigen::VectorXd::Zero(np + 1);
    req.x.head(np) = fold.model.Pack();
    if (opt.reference == ReferenceMode::kUnknownConstant) req.x[np] = fold.reference_nT;
    req.total_samples = num_samples;
    req.stride = num_samples + 1;
    req.block_length = sel.block_length;
    req.parity = 1 - parity;
    const PartialSums other = sums(req);
    ss += other.ss_all;
    count += other.num_inliers;
  }
  return count > 0 ? std::sqrt(ss / static_cast<double>(count))
                   : std::numeric_limits<double>::quiet_NaN();
}

std::vector<FitResult> LevelLadder(const FitOptions& options,
                                   const std::function<FitResult(const FitOptions&)>& fit,
                                   const std::function<double(const FitOptions&)>& holdout) {
  std::vector<FitResult> out;
  for (ModelLevel level : kModelLevels) {
    FitOptions o = options;
    o.level = level;
    // A term enters the ladder at the levels it acts on: τ shifts S·u (full), k the scales.
    o.estimate_time_shift = options.estimate_time_shift && level == ModelLevel::kFull;
    o.estimate_temperature_scale = options.estimate_temperature_scale && level != ModelLevel::kBias;
    out.push_back(fit(o));
    out.back().holdout_rmse_nT = holdout(o);
    if (level == options.level) break;
  }
  return out;
}

}  // namespace estimation_detail

namespace {

void CheckInputs(const DatasetView& data, const FitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("fit options: " + why);
  data.Validate();
  if (options.reference == ReferenceMode::kGiven && !data.has_reference()) {
    throw InputError(
        "the data set has no reference magnitude: give one (a constant, a column or a field "
        "model) or fit with an unknown constant reference",
        std::string(data.source));
  }
}

/// Two-fold hold-out RMSE over alternating blocks (see FitResult::holdout_rmse_nT); NaN if a fold
/// cannot be fitted.
double HoldoutRmse(const DatasetView& data, const FitOptions& options) {
  if (!estimation_detail::UsesModelTerms(options)) {  // no model term: through the sums
    const SumFunction sums = [&](const SumRequest& req) {
      return estimation_detail::AccumulateValidatedChunk(data, 0, req, options.num_threads);
    };
    return estimation_detail::HoldoutRmseFromSums(sums, data.aux_names, options, data.size());
  }
  // The extended model's residuals need neighbouring samples (τ): evaluated in memory.
  constexpr int kBlocks = 10;
  const Eigen::Index n = data.size();
  estimation_detail::SampleSelection sel;
  sel.block_length = std::max<Eigen::Index>(1, (n + kBlocks - 1) / kBlocks);
  double ss = 0.0;
  Eigen::Index count = 0;
  const bool unknown_ref = options.reference == ReferenceMode::kUnknownConstant;
  for (int parity = 0; parity < 2; ++parity) {
    sel.parity = parity;
    const FitResult fold = estimation_detail::FitImpl(data, options, sel);
    if (!fold.summary.IsUsable()) return std::numeric_limits<double>::quiet_NaN();
    const estimation_detail::TermResidual res(fold.model,
                                              estimation_detail::TermSetupOf(data, options, fold),
                                              estimation_detail::TermValuesOf(fold), data);
    for (Eigen::Index i = 0; i < n; ++i) {
      if (sel.Uses(i)) continue;  // evaluate on the other fold
      const double ref = unknown_ref ? fold.reference_nT : data.ref_nT[i];
      const double r = res.Evaluate(i, ref);
      if (!std::isfinite(r)) continue;
      ss += r * r;
      ++count;
    }
  }
  return count > 0 ? std::sqrt(ss / static_cast<double>(count))
                   : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

FitResult Calibrate(const DatasetView& data, const FitOptions& options) {
  CheckInputs(data, options);
  if (options.noise_variance_nT2 > 0 && data.has_reference()) {  // R read as R + σ²/R
    const estimation_detail::NoisyReference noisy(data, options.noise_variance_nT2);
    FitOptions o = options;
    o.noise_variance_nT2 = 0.0;
    FitResult r = Calibrate(noisy.view(), o);
    r.noise_variance_nT2 = options.noise_variance_nT2;
    return r;
  }
  if (options.estimate_bias_drift) {
    const estimation_detail::DriftProblem drift(data, options);
    const Dataset& aug = drift.augmented();
    return drift.Strip(estimation_detail::FitImpl(aug, drift.Transform(options), {}), options);
  }
  return estimation_detail::FitImpl(data, options, {});
}

std::vector<FitResult> CompareModelLevels(const DatasetView& data, const FitOptions& options) {
  CheckInputs(data, options);
  if (options.noise_variance_nT2 > 0 && data.has_reference()) {  // R read as R + σ²/R
    const estimation_detail::NoisyReference noisy(data, options.noise_variance_nT2);
    FitOptions o = options;
    o.noise_variance_nT2 = 0.0;
    std::vector<FitResult> levels = CompareModelLevels(noisy.view(), o);
    for (FitResult& r : levels) r.noise_variance_nT2 = options.noise_variance_nT2;
    return levels;
  }
  if (options.estimate_bias_drift) {
    const estimation_detail::DriftProblem drift(data, options);
    const Dataset& aug = drift.augmented();
    return estimation_detail::LevelLadder(
        options,
        [&](const FitOptions& o) {
          return drift.Strip(estimation_detail::FitImpl(aug, drift.Transform(o), {}), o);
        },
        [&](const FitOptions& o) { return HoldoutRmse(aug, drift.Transform(o)); });
  }
  return estimation_detail::LevelLadder(
      options, [&](const FitOptions& o) { return estimation_detail::FitImpl(data, o, {}); },
      [&](const FitOptions& o) { return HoldoutRmse(data, o); });
}

LmResult MinimizeLevenbergMarquardt(
    const std::function<PartialSums(const Eigen::VectorXd&)>& normal, const Eigen::VectorXd& x0,
    const std::vector<int>& free, int num_channels, bool unknown_reference,
    const FitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("fit options: " + why);
  // Entries after R (e.g. the alignment rotation of the vector fit) are passed through.
  if (x0.size() < NumParameters(num_channels) + 1) {
    throw std::invalid_argument("the start vector has " + std::to_string(x0.size()) +
                                " values, expected at least " +
                                std::to_string(NumParameters(num_channels) + 1) + " (9 + 3K + 1)");
  }
  estimation_detail::DenseLmProblem<PartialSums> problem;
  problem.evaluate = normal;
  problem.free = free;
  problem.num_channels = num_channels;
  problem.unknown_reference = unknown_reference;
  estimation_detail::LmRun<Eigen::VectorXd, PartialSums> lm =
      estimation_detail::MinimizeLm(problem, x0, estimation_detail::LmOptions::Of(options));
  LmResult out;
  out.x = std::move(lm.x);
  out.normal = std::move(lm.normal);
  out.summary = lm.summary;
  out.reflected_steps = lm.reflected_steps;
  return out;
}

Eigen::VectorXd MagnitudeResiduals(const SensorModel& model, const DatasetView& data,
                                   double constant_reference_nT) {
  if (model.num_channels() != data.num_channels()) {
    throw InputError("the model has " + std::to_string(model.num_channels()) +
                         " telemetry channels but the data set has " +
                         std::to_string(data.num_channels()),
                     std::string(data.source));
  }
  if (!data.has_reference() && !(constant_reference_nT > 0)) {
    throw InputError("no reference magnitude: the data set has none and no constant was given",
                     std::string(data.source));
  }
  const MagnitudeResidual res(model);
  const int k = data.num_channels();
  Eigen::VectorXd r(data.size());
  Eigen::VectorXd u(k);
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    const double ref = data.has_reference() ? data.ref_nT[i] : constant_reference_nT;
    const Eigen::Vector3d y = data.Raw(i);
    data.Channels(i, u.data());
    r[i] = res.Evaluate(y.data(), k > 0 ? u.data() : nullptr, ref, nullptr);
  }
  return r;
}

}  // namespace magcal
