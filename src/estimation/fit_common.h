#pragma once
// The steps the partial-sum fit (calibrate.cpp) and the in-memory extended fit (fit_extended.cpp)
// share. Internal to magcal_estimation.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "diagnostics.h"
#include "magcal/estimation/calibrate.h"
#include "parameters.h"

namespace magcal::estimation_detail {

/// The result before fitting: identity model, zero covariance, the estimated flags of `free`.
FitResult InitResult(const std::vector<std::string>& channel_names, const FitOptions& opt,
                     const std::vector<int>& free);

/// Checks on the data before fitting: enough samples for the refinement and the linear start,
/// channels excited and not collinear (when S is estimated).
void CheckDataBeforeFit(const std::vector<std::string>& channel_names, const FitOptions& opt,
                        const ParameterPlan& plan, Eigen::Index n_used, const ChannelStats& stats,
                        FitResult* res);

/// Diagnostics of the refinement itself: rejected steps, failure, iteration limit.
void ReportRefinement(const FitSummary& summary, int reflected_steps, const FitOptions& opt,
                      FitResult* res);

/// Covariance σ²·(JᵀWJ)⁻¹ of the free parameters (pseudo-inverse after scaling to unit diagonal),
/// scattered into the result's packed covariance, σ and correlation. Returns the condition number
/// of the scaled normal matrix.
double FillCovariance(const Eigen::MatrixXd& jtj, double sum_weight, double sum_weighted_r2,
                      const std::vector<int>& free, int np, FitResult* res);

/// Diagnostics after the fit: conditioning, unsupported parameters, no improvement, the scale
/// factors against the reference (if `check_scale_factors` and the reference is given; the
/// partial-sum fit checks them, the in-memory fit with model terms does not), outliers.
void DiagnoseFit(const FitOptions& opt, const std::vector<int>& free, int np, double condition,
                 const Eigen::VectorXd& ext, const ChannelStats& stats, double field_rms_nT,
                 double outlier_limit, bool check_scale_factors, FitResult* res);

}  // namespace magcal::estimation_detail
