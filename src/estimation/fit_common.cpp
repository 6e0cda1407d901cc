// The steps the partial-sum fit (calibrate.cpp) and the in-memory extended fit (fit_extended.cpp)
// share: the result before fitting, the checks on the data, the refinement's diagnostics, the
// covariance of the fitted part and the diagnostics after the fit.
#include "fit_common.h"

#include <algorithm>
#include <cmath>

#include "diagnostics.h"
#include "magcal/core/format.h"
#include "normal_equations.h"
#include "terms.h"

namespace magcal::estimation_detail {

/// The result before fitting: identity model, zero covariance, the estimated flags of `free`.
FitResult InitResult(const std::vector<std::string>& channel_names, const FitOptions& opt,
                     const std::vector<int>& free) {
  const int k = static_cast<int>(channel_names.size());
  const int np = NumParameters(k);
  FitResult res;
  res.level = opt.level;
  res.reference = opt.reference;
  res.model = SensorModel::Identity(k);
  res.channel_names = channel_names;
  res.parameter_names = SensorModel::ParameterNames(channel_names);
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
void CheckDataBeforeFit(const std::vector<std::string>& channel_names, const FitOptions& opt,
                        const ParameterPlan& plan, Eigen::Index n_used, const ChannelStats& stats,
                        FitResult* res) {
  const int p = static_cast<int>(plan.free.size());
  namespace th = diagnostic_thresholds;
  const int k = static_cast<int>(channel_names.size());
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
  if (with_s && s_free) CheckChannels(stats, channel_names, &res->diagnostics);
}

/// Diagnostics of the refinement itself: rejected steps, failure, iteration limit.
void ReportRefinement(const FitSummary& summary, int reflected_steps, const FitOptions& opt,
                      FitResult* res) {
  if (reflected_steps > 0) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kInfo, "reflected_step",
        std::to_string(reflected_steps) +
            " trial steps would have made a scale factor non-positive (a reflected axis) or an "
            "angle reach 90° and were rejected",
        reflected_steps, 0.0));
  }
  if (summary.status == FitStatus::kFailed) {
    res->diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kError, "convergence",
                                              "the refinement failed: " + summary.message, 0.0,
                                              0.0));
  }
  if (summary.status == FitStatus::kMaxIterations) {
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
double FillCovariance(const Eigen::MatrixXd& jtj, double sum_weight, double sum_weighted_r2,
                      const std::vector<int>& free, int np, FitResult* res) {
  const int p = static_cast<int>(free.size());
  double condition = 0.0;
  const Eigen::MatrixXd cov_free = FreeCovariance(jtj, sum_weight, sum_weighted_r2, &condition);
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

/// Diagnostics after the fit: conditioning, unsupported parameters, no improvement, outliers.
void DiagnoseFit(const FitOptions& opt, const std::vector<int>& free, int np, double condition,
                 const Eigen::VectorXd& ext, const ChannelStats& stats, double field_rms_nT,
                 double outlier_limit, bool check_scale_factors, FitResult* res) {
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
  if (check_scale_factors && opt.reference != ReferenceMode::kUnknownConstant) {
    if (auto d = ScaleFactorDiagnostic(res->model)) res->diagnostics.push_back(std::move(*d));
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

}  // namespace magcal::estimation_detail
