#pragma once
// Attitude-aided vector calibration: when the attitude of the body is known (star tracker, an
// autopilot's EKF) and the reference is a vector field model (IGRF/WMM rotated into the frame the
// attitude refers to), the full distortion T·R_sensor_from_body — the lower-triangular T of the
// scalar fit times the alignment rotation that magnitudes cannot see — plus bias and S are fitted
// to the vector residuals
//
//     r_i = T·R(θ)·B_body,i + bias + S·u_i − raw_i      (nT, sensor frame),
//     B_body,i = R_body_from_ref,i · B_ref,i,           R(θ) = exp([θ]×),
//
// as Olsen et al. (Earth Planets Space 72:48, 2020) for CryoSat-2 and Stolle et al. (EPS 73:51,
// 2021) for GRACE-FO calibrate platform magnetometers against star-tracker attitude.
//
// The start: the scalar (magnitude) fit gives T, bias and S; the rotation comes from the
// closed-form orthogonal Procrustes (Wahba) solution, by SVD, between the scalar-calibrated
// vectors and B_body; then Levenberg–Marquardt on the vector residuals, with the covariance and
// diagnostics of the scalar fit's machinery (docs/estimation.md, "Attitude-aided vector
// calibration").
#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {

/// The attitude and the reference field vector of every sample.
struct AttitudeReference {
  /// 4×N attitude q_ref_from_body as unit Hamilton quaternions (w, x, y, z), v_ref = q v_body q*
  /// (read files with ReferenceFromBody, attitude.h).
  Eigen::Matrix4Xd q_ref_from_body = Eigen::Matrix4Xd(4, 0);
  /// 3×N reference field (nT) in the reference frame the attitude refers to (e.g. IGRF in NED
  /// for a drone's EKF attitude; in ECEF or TEME for a satellite's star tracker).
  Eigen::Matrix3Xd b_ref_nT = Eigen::Matrix3Xd(3, 0);
  std::string frame = "ned";  ///< name of the reference frame, recorded in Alignment
  std::string convention;     ///< how the file's quaternions were read (attitude.h), for messages

  Eigen::Index size() const { return q_ref_from_body.cols(); }
  /// Throws InputError (naming `source` and the sample) unless both have n columns, every value
  /// is finite, every quaternion has a norm within 1e-3 of 1 and every field is non-zero.
  void Validate(Eigen::Index n, const std::string& source) const;
};

/// B_body (3×N, nT) = R_body_from_ref · B_ref: the reference field in the attitude's body axes.
Eigen::Matrix3Xd ReferenceInBody(const AttitudeReference& attitude);

/// Options of the vector fit. Plain struct with documented defaults.
struct VectorFitOptions {
  /// The scalar fit that starts the vector fit, and the level both fit. The vector fit needs the
  /// plain model with a given reference and the squared loss: no prior, held or fixed parameters,
  /// no model terms (IsValid says so).
  FitOptions scalar;
  /// Error "attitude_mismatch" when the per-axis RMS of the vector residuals exceeds this many
  /// times the magnitude residual RMS of the scalar fit (both nT): the attitude, its convention,
  /// its time stamps or the reference frame do not match the magnetometer.
  double mismatch_ratio = 10.0;
  /// Warning "attitude_noise" beyond this ratio (attitude noise or a time offset that the vector
  /// residuals see and the magnitudes do not).
  double noise_ratio = 3.0;
  bool IsValid(std::string* why = nullptr) const;
};

/// The vector fit and the scalar fit that started it.
struct VectorFitResult {
  /// T, bias, S (model, covariance over 9 + 3K) and the alignment rotation θ with its 1σ; the
  /// magnitude RMSE fields are those of the final model, the vector RMSE is in `alignment`;
  /// BIC from the 3N vector residuals.
  FitResult fit;
  FitResult scalar;  ///< the magnitude fit of the start
  /// Covariance over [packed model (9 + 3K), θ (3)] (nT, rad, ...), zero rows where held.
  Eigen::MatrixXd covariance_with_rotation;
  /// Wahba rotation of the start (sensor from body) and the RMS (nT, per axis) it left.
  Eigen::Matrix3d start_sensor_from_body = Eigen::Matrix3d::Identity();
  double start_rmse_nT = 0.0;
};

/// Fits T, bias, S and the alignment rotation to `data` (raw, channels, ref_nT = |B_ref|) with
/// the attitude and reference vectors of `attitude`. Never throws for numerical trouble (see the
/// summary and the diagnostics "attitude_mismatch", "attitude_noise", "conditioning", ...);
/// throws InputError for invalid options or data.
VectorFitResult CalibrateVector(const Dataset& data, const AttitudeReference& attitude,
                                const VectorFitOptions& options = {});

/// The vector fit at every model level up to `options.scalar.level` (bias, bias-scale, constant,
/// full), in that order, each with its own scalar start: their BICs (from the 3N vector
/// residuals) compare them (SelectBestLevel). The hold-out RMSE is not computed (0).
std::vector<VectorFitResult> CompareVectorLevels(const Dataset& data,
                                                 const AttitudeReference& attitude,
                                                 const VectorFitOptions& options = {});

/// The vector residuals r_i = T·R·B_body,i + bias + S·u_i − raw_i (3×N, nT, sensor frame).
Eigen::Matrix3Xd VectorResiduals(const SensorModel& model, const Eigen::Matrix3d& sensor_from_body,
                                 const Dataset& data,
                                 const Eigen::Ref<const Eigen::Matrix3Xd>& b_body_nT);

/// The calibrated field in the body axes, R_body_from_sensor·Correct(raw, u) (nT).
Eigen::Vector3d CorrectToBody(const SensorModel& model, const Alignment& alignment,
                              const Eigen::Vector3d& raw_nT,
                              const Eigen::Ref<const Eigen::VectorXd>& u);

}  // namespace magcal
