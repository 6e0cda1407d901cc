#pragma once
// Attitude-independent calibration: the closed-form start (closed_form.h), Levenberg–Marquardt
// refinement of the magnitude residual (§2.2), covariance (§2.3) and diagnostics (§2.4).
//
// This header is the contract the CLI, the real-time code and the reports are written against:
// fields may be added; renaming one means changing its users in the same commit.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"

namespace magcal {

/// How much of the sensor model a fit estimates. Parameters a level does not estimate stay at
/// their nominal value (scale 1, angle 0, S 0) and have zero variance.
enum class ModelLevel {
  kBias,       ///< bias only (3 parameters)
  kBiasScale,  ///< bias and per-axis scale factors (6)
  kConstant,   ///< Foster–Elkaim: bias, scales, non-orthogonality angles (9)
  kFull,       ///< Springmann–Cutler: the 9 constant parameters plus S, 3 per channel (9 + 3K)
};
std::string_view ToString(ModelLevel level);  ///< "bias", "bias-scale", "constant", "full"
/// Every level, in order (the names of ToString are the one spelling: CLI, JSON, reports).
inline constexpr ModelLevel kModelLevels[] = {ModelLevel::kBias, ModelLevel::kBiasScale,
                                              ModelLevel::kConstant, ModelLevel::kFull};
/// Parses the names above (throws InputError on anything else).
ModelLevel ParseModelLevel(std::string_view name);

/// Where the reference magnitude R comes from.
enum class ReferenceMode {
  kGiven,  ///< Dataset::ref_nT, per sample (a constant, a column, or a field model)
  /// R is constant but unknown (ground data): the shape is fitted, R estimated. The overall scale
  /// is unobservable; convention: the x scale factor a = 1 (not estimated, σ = 0) and
  /// FitResult::reference_nT is |B| in raw x-axis units (see docs/estimation.md).
  kUnknownConstant,
};
std::string_view ToString(ReferenceMode mode);  ///< "given", "unknown-constant"

/// Robust loss applied to the residual r (nT); scale s = FitOptions::loss_scale_nT.
enum class LossFunction {
  kSquared,  ///< plain least squares
  kHuber,    ///< quadratic within ±s, linear beyond
  kCauchy,   ///< s²·log(1 + (r/s)²)
};
std::string_view ToString(LossFunction loss);  ///< "squared", "huber", "cauchy"
LossFunction ParseLossFunction(std::string_view name);

/// Options of a fit. Plain struct with documented defaults.
struct FitOptions {
  ModelLevel level = ModelLevel::kFull;
  ReferenceMode reference = ReferenceMode::kGiven;
  LossFunction loss = LossFunction::kSquared;
  /// Scale of the robust loss (nT); 0 chooses 2.5 × the robust σ (1.4826 × MAD) of the residuals
  /// of the closed-form start.
  double loss_scale_nT = 0.0;
  /// A sample whose final residual exceeds this many robust σ is reported as an outlier.
  double outlier_threshold_sigma = 5.0;
  int max_iterations = 50;
  /// Stop when the relative decrease of the cost falls below this.
  double function_tolerance = 1e-12;
  /// Stop when the relative step |Δp| / (|p| + tol) falls below this.
  double parameter_tolerance = 1e-10;
  /// Threads for accumulating the normal equations (1 = the calling thread only).
  int num_threads = 1;
  /// Refine from the identity model instead of the closed-form start (for comparison only).
  bool start_from_identity = false;

  /// True if every option is in range; otherwise false with the reason in `why`.
  bool IsValid(std::string* why = nullptr) const;
};

enum class DiagnosticSeverity { kInfo, kWarning, kError };
std::string_view ToString(DiagnosticSeverity severity);  ///< "info", "warning", "error"

/// One finding about the data or the fit, in words a user can act on.
struct Diagnostic {
  DiagnosticSeverity severity = DiagnosticSeverity::kInfo;
  /// Stable machine-readable code: "coverage", "channel_excitation", "collinear_channels",
  /// "conditioning", "unsupported_parameter", "convergence", "no_improvement", "too_few_samples",
  /// "non_finite", "outliers".
  std::string code;
  std::string message;     ///< what was found and what to do about it
  double value = 0.0;      ///< the measured quantity (e.g. coverage fraction)
  double threshold = 0.0;  ///< the documented threshold it was compared with
};

enum class FitStatus {
  kConverged,      ///< a tolerance was met
  kMaxIterations,  ///< stopped at max_iterations; the result may still be usable
  kFailed,         ///< numerical failure (singular normal matrix, non-finite cost, ...)
  kRefused,        ///< the data cannot support the requested model (see diagnostics)
};
std::string_view ToString(
    FitStatus status);  ///< "converged", "max-iterations", "failed", "refused"

/// Outcome of the solver, Ceres-style.
struct FitSummary {
  FitStatus status = FitStatus::kFailed;
  std::string message;  ///< why the solver stopped, in words
  int iterations = 0;
  double initial_cost = 0;  ///< ½Σρ(r²) at the start of the refinement (nT²)
  double final_cost = 0;    ///< ½Σρ(r²) at the end (nT²)
  double time_s = 0;        ///< wall time of the whole fit
  bool IsUsable() const {
    return status == FitStatus::kConverged || status == FitStatus::kMaxIterations;
  }
  /// A one-paragraph report of the solve.
  std::string BriefReport() const;
};

/// The result of a fit at one model level.
struct FitResult {
  ModelLevel level = ModelLevel::kFull;
  SensorModel model;  ///< all 9 + 3K parameters; those the level does not estimate are nominal
  std::vector<std::string> channel_names;    ///< K names, as in the data set
  std::vector<std::string> parameter_names;  ///< 9 + 3K, SensorModel::ParameterNames order
  std::vector<bool> estimated;               ///< 9 + 3K: does this level estimate the parameter
  Eigen::MatrixXd covariance;                ///< (9+3K)² over the packed vector (zero if fixed)
  Eigen::VectorXd sigma;                     ///< 1σ of each packed parameter
  Eigen::MatrixXd correlation;               ///< correlation matrix (identity rows if fixed)
  ReferenceMode reference = ReferenceMode::kGiven;
  double reference_nT = 0.0;  ///< estimated constant |B| (kUnknownConstant), else 0
  double reference_sigma_nT = 0.0;
  Eigen::Index num_samples = 0;
  double rmse_before_nT = 0.0;  ///< RMS of |raw| − R (uncalibrated)
  double rmse_after_nT = 0.0;  ///< RMS of |A(raw − c)| − R over the samples not flagged outliers
  double rmse_all_nT = 0.0;    ///< the same over every sample
  double bic = 0.0;            ///< Bayesian information criterion N·ln(RSS/N) + p·ln(N)
  /// Hold-out RMSE (nT), filled by CompareModelLevels (0 otherwise): the data are cut into 10
  /// blocks of consecutive samples; the model is fitted on the even blocks and evaluated on the
  /// odd ones, then the other way round, and the two RMSEs are combined (root mean square).
  double holdout_rmse_nT = 0.0;
  /// Samples (0-based) whose final |residual| exceeds FitOptions::outlier_threshold_sigma × the
  /// robust σ (1.4826·MAD) of the final residuals, whatever the loss; sorted.
  std::vector<Eigen::Index> outliers;
  std::vector<Diagnostic> diagnostics;
  FitSummary summary;

  /// Angle (deg) that a magnitude error of `rmse_nT` subtends at a field of `field_nT`: the
  /// attitude accuracy a calibrated magnetometer can support (rmse / |B| in radians, in degrees).
  static double AngularAccuracyDeg(double rmse_nT, double field_nT);
  bool HasErrors() const;  ///< any diagnostic of severity kError
};

/// Fits `options.level` to `data`; never throws for numerical trouble (see summary and
/// diagnostics), throws InputError for invalid options or a data set that fails Validate().
/// Thread-safety: no shared or global state; concurrent calls (on the same const data or not)
/// are safe. With options.num_threads > 1 the call itself uses that many threads.
FitResult Calibrate(const Dataset& data, const FitOptions& options = {});

/// Fits every model level up to `options.level` (bias, bias-scale, constant, full) on the same
/// data, in that order.
std::vector<FitResult> CompareModelLevels(const Dataset& data, const FitOptions& options = {});

/// Magnitude residuals |model.Correct(raw_i, u_i)| − R_i (nT) of a data set; R_i from
/// data.ref_nT, or `constant_reference_nT` when data has no reference.
Eigen::VectorXd MagnitudeResiduals(const SensorModel& model, const Dataset& data,
                                   double constant_reference_nT = 0.0);

}  // namespace magcal
