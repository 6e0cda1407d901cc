#pragma once
// Attitude-independent calibration: the closed-form start (closed_form.h), Levenberg–Marquardt
// refinement of the magnitude residual (§2.2), covariance (§2.3) and diagnostics (§2.4).
//
// This header is the contract the CLI, the real-time code and the reports are written against:
// fields may be added; renaming one means changing its users in the same commit.

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/progress.h"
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
/// The expected magnitude (nT) of a field of magnitude `r_nT` read through isotropic noise of
/// variance `variance_nT2` per axis, to second order: r + σ²/r (the two components across the
/// field add σ²/(2r) each; the one along it adds nothing on average).
inline double NoisyMagnitude(double r_nT, double variance_nT2) {
  return r_nT + variance_nT2 / r_nT;
}
/// The default level of data with `num_channels` telemetry channels: full (the bias varies with
/// the channels) with channels, else constant. The one home of that rule (CLI, Python, Dask,
/// validate, report, track).
ModelLevel DefaultLevel(int num_channels);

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

/// Groups of sensor-model parameters a fit can hold at a prior calibration's values (staged
/// calibration: the shape and bias from the ground, only S on flight data).
struct ParameterGroups {
  bool scale = false;     ///< a, b, c
  bool angles = false;    ///< rho, phi, lambda
  bool bias = false;      ///< bias_x_nT, bias_y_nT, bias_z_nT
  bool channels = false;  ///< every S coefficient (s_<axis>_<channel>)
  bool Any() const { return scale || angles || bias || channels; }
};
/// Parses a comma-separated list of "scale", "angles", "shape" (= scale,angles), "bias",
/// "channels" (or "s"); throws InputError on anything else. "" gives no group.
ParameterGroups ParseParameterGroups(std::string_view list);
/// The inverse of ParseParameterGroups ("scale,angles,bias,channels"; "" for none).
std::string ToString(const ParameterGroups& groups);

/// One parameter held at a value during the fit.
struct FixedParameter {
  /// A name of FitResult::parameter_names ("a", "rho_rad", "bias_x_nT", "s_y_i_px", ...) or of
  /// a model term ("tau_s", "k_x_per_degC", "k_y_per_degC", "k_z_per_degC").
  std::string name;
  /// The value in the parameter's unit; empty: the prior's value (nominal without a prior).
  std::optional<double> value;
};
/// Parses "NAME" or "NAME=VALUE" (throws InputError on a malformed value).
FixedParameter ParseFixedParameter(std::string_view text);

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
  /// Called at the start of each Levenberg–Marquardt refinement and after each of its trial
  /// steps (phase "fitting, level <level>", `done` the steps so far, unit "iterations", `total`
  /// 0: the number needed is not known ahead), the last time with `finished`. A fit may refine
  /// more than once (a robust refit, the hold-out fits). Empty (default): none.
  ProgressCallback progress;

  // --- Staged calibration: prior values, held groups, fixed parameters ------------------------
  /// A prior calibration (e.g. from the ground): every parameter the fit does not estimate takes
  /// the prior's value instead of the nominal one (scale 1, angle 0, bias 0, S 0). Its channel
  /// count must be 0 (S taken as 0) or the data's K, in the data's channel order (see
  /// AlignPriorChannels). Unset: nominal values.
  std::optional<SensorModel> prior;
  /// Groups held at the prior's (or nominal) values although the level would estimate them.
  ParameterGroups hold;
  /// Single parameters held: at the given value, else the prior's, else the nominal one.
  std::vector<FixedParameter> fixed;

  // --- Model terms (off by default) -------------------------------------------------------------
  /// Time shift τ (s) between the magnetometer and the telemetry channels: the channels enter
  /// the model as u(t_i − τ), interpolated (cubic Hermite, Catmull–Rom tangents) between their
  /// samples. Needs strictly increasing time stamps and the S terms (level full).
  bool estimate_time_shift = false;
  /// |τ| bound (s): the start profiles the cost over [−max, max] and the refinement stays inside.
  double time_shift_max_s = 2.0;
  /// Points of the start's τ profile (odd, ≥ 3); each is one closed-form solve.
  int time_shift_grid_points = 41;
  /// Temperature channel θ (°C), by name: with estimate_temperature_scale, the scale factors
  /// follow a(θ) = a·(1 + k_x(θ − θ₀)) (likewise b, c): T(θ) = (I + diag(k)(θ − θ₀))·T. Without
  /// it, the channel is only checked for an unmodelled temperature scale effect. The channel
  /// stays an ordinary channel too (offsets linear in θ, S). Empty: channels whose name contains
  /// "temp" or "degc" (any case) are checked.
  std::string temperature_channel;
  bool estimate_temperature_scale = false;
  /// θ₀ (°C); NaN (the default) = the mean of θ over the fitted samples.
  double temperature_reference_degC = std::numeric_limits<double>::quiet_NaN();
  /// Slow linear drift of the bias, an alternative to bins: b(t) = b₀ + ḃ·(t − t₀)/86400 with
  /// ḃ in nT/day per sensor axis (sensor frame) and t in the data's seconds; b₀ is the bias at
  /// t₀. Needs the time of every sample. Estimated as the S column of a channel (t − t₀)/86400
  /// (days), so it takes the closed-form start, the refinement and the covariance of S; at
  /// every level (below full the real channels' S stay at the prior / nominal values).
  bool estimate_bias_drift = false;
  /// t₀ (s, the data's time base); NaN (the default) = the mean time of the samples.
  double bias_drift_reference_time_s = std::numeric_limits<double>::quiet_NaN();

  /// The noise bias of a magnitude fit (docs/estimation.md, "Noise bias"): with isotropic noise
  /// of variance σ² per axis (nT²) on the calibrated field, E|B + n| = |B| + σ²/|B| to second
  /// order, so a fit of |Â(y − c)| to R shrinks Â by about σ²/R². With σ² > 0 a given
  /// reference R is compared as NoisyMagnitude(R, σ²) = R + σ²/R, which removes the bias to
  /// that order. 0 (the default): R as given. The calibrate job sets it from the residual of a
  /// first fit when the bias matters against the scale factors' 1σ.
  double noise_variance_nT2 = 0.0;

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

/// The rotation from the attitude's body axes to the sensor axes, fitted by the attitude-aided
/// vector calibration (vector_calibration.h); magnitudes alone cannot see it.
struct Alignment {
  bool estimated = false;  ///< false: scalar fit, no alignment known (identity assumed)
  /// Rotation vector θ (rad, sensor frame): R_sensor_from_body = exp([θ]×), so that
  /// raw = T·R_sensor_from_body·B_body + bias + S·u.
  Eigen::Vector3d rotation_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation_sigma_rad = Eigen::Vector3d::Zero();  ///< 1σ of θ (rad)
  /// The frame the attitude rotates the body into and the reference vectors are given in:
  /// "ned", "ecef", "teme", or as the user named it.
  std::string reference_frame;
  std::string attitude_convention;  ///< as the attitude was read (ToString(AttitudeConvention))
  /// RMS over samples and axes of R_body_from_sensor·Correct(raw) − B_body (nT): the vector
  /// accuracy (in the start: the scalar fit with the identity alignment).
  double vector_rmse_nT = 0.0;
  double vector_rmse_start_nT = 0.0;
  Eigen::Matrix3d SensorFromBody() const;  ///< exp([θ]×)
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
  /// σ² (nT², per axis) the reference was corrected with for the noise bias (FitOptions::
  /// noise_variance_nT2); 0: none.
  double noise_variance_nT2 = 0.0;
  /// Hold-out RMSE (nT), filled by CompareModelLevels (0 otherwise): the data are cut into 10
  /// blocks of consecutive samples; the model is fitted on the even blocks and evaluated on the
  /// odd ones, then the other way round, and the two RMSEs are combined (root mean square).
  double holdout_rmse_nT = 0.0;
  /// Samples (0-based) whose final |residual| exceeds FitOptions::outlier_threshold_sigma × the
  /// robust σ (1.4826·MAD) of the final residuals, whatever the loss; sorted.
  std::vector<Eigen::Index> outliers;
  /// Time shift τ (s) and its 1σ; 0 when not estimated (sigma 0 also when held by `fixed`).
  double time_shift_s = 0.0;
  double time_shift_sigma_s = 0.0;
  /// The start's profile over τ: grid (s) and the RMS magnitude residual (nT) of the
  /// closed-form solve at each point (empty without the time-shift term).
  std::vector<double> time_shift_profile_s, time_shift_profile_rmse_nT;
  /// Temperature scale coefficients k (1/°C) per sensor axis, their 1σ, θ₀ (°C) and the channel
  /// (zero / empty without the temperature term).
  Eigen::Vector3d temperature_scale_per_degC = Eigen::Vector3d::Zero();
  Eigen::Vector3d temperature_scale_sigma_per_degC = Eigen::Vector3d::Zero();
  double temperature_reference_degC = 0.0;
  std::string temperature_channel;
  /// Linear bias drift ḃ (nT/day, sensor frame) and its 1σ, and t₀ (s, the data's time base):
  /// bias(t) = model.bias_nT + ḃ·(t − t₀)/86400. Zero (and has_bias_drift false) without it.
  bool has_bias_drift = false;
  Eigen::Vector3d bias_drift_nT_per_day = Eigen::Vector3d::Zero();
  Eigen::Vector3d bias_drift_sigma_nT_per_day = Eigen::Vector3d::Zero();
  double bias_drift_reference_time_s = 0.0;
  /// The alignment rotation (attitude-aided vector calibration only; else not estimated).
  Alignment alignment;
  std::vector<Diagnostic> diagnostics;
  FitSummary summary;
  bool HasErrors() const;  ///< any diagnostic of severity kError
};

/// Fits `options.level` to `data`; never throws for numerical trouble (see summary and
/// diagnostics), throws InputError for invalid options or a data set that fails Validate().
/// Thread-safety: no shared or global state; concurrent calls (on the same const data or not)
/// are safe. With options.num_threads > 1 the call itself uses that many threads.
FitResult Calibrate(const DatasetView& data, const FitOptions& options = {});

/// Fits every model level up to `options.level` (bias, bias-scale, constant, full) on the same
/// data, in that order.
std::vector<FitResult> CompareModelLevels(const DatasetView& data, const FitOptions& options = {});

/// A prior calibration's S columns reordered to `data_channels` by name: a data channel the prior
/// does not have gets S = 0; a prior channel the data do not have is dropped (listed in
/// `dropped` if given). A prior with no channels gives S = 0 throughout.
SensorModel AlignPriorChannels(const SensorModel& prior,
                               const std::vector<std::string>& prior_channels,
                               const std::vector<std::string>& data_channels,
                               std::vector<std::string>* dropped = nullptr);

/// Magnitude residuals |model.Correct(raw_i, u_i)| − R_i (nT) of a data set; R_i from
/// data.ref_nT, or `constant_reference_nT` when data has no reference.
Eigen::VectorXd MagnitudeResiduals(const SensorModel& model, const DatasetView& data,
                                   double constant_reference_nT = 0.0);

}  // namespace magcal
