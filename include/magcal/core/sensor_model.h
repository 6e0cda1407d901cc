#pragma once
// The magnetometer error model of Foster & Elkaim (2008), extended with the time-varying bias of
// Springmann & Cutler (2012):
//
//     raw_nT = T·B_nT + bias_nT + S·u          (sensor frame)
//
// T is lower-triangular (scale factors a, b, c; non-orthogonality angles rho, phi, lambda):
//
//     T = [ a              0                    0              ]
//         [ b·sin(rho)     b·cos(rho)           0              ]
//         [ c·sin(lambda)  c·sin(phi)·cos(lambda)  c·cos(phi)·cos(lambda) ]
//
// and S (3×K) maps K telemetry channels u (each in its own unit: A, V, degC, ...) to a bias in nT.
// Any 3×3 distortion is (lower-triangular)·(rotation); magnitudes cannot see the rotation, so the
// lower-triangular T is exactly what an attitude-independent fit can observe.
//
// Invariants of a valid model: a, b, c > 0 (a reflected solution fits every magnitude and gets
// every vector wrong), |rho|, |phi|, |lambda| < pi/2, all values finite.

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

namespace magcal {

/// Number of parameters of the full model with K telemetry channels: 9 + 3K.
constexpr int NumParameters(int num_channels) { return 9 + 3 * num_channels; }

/// Indices into the packed parameter vector p = [a b c rho phi lambda bias_x bias_y bias_z
/// S(:,0) S(:,1) ...]: S is stored channel by channel (x, y, z coefficients of channel k at
/// 9 + 3k, 9 + 3k + 1, 9 + 3k + 2).
namespace param {
constexpr int kA = 0, kB = 1, kC = 2, kRho = 3, kPhi = 4, kLambda = 5;
constexpr int kBiasX = 6, kBiasY = 7, kBiasZ = 8, kFirstS = 9;
constexpr int S(int channel, int axis) { return kFirstS + 3 * channel + axis; }
}  // namespace param

/// T from the six shape parameters (scales dimensionless, angles in rad). Scalar-templated so
/// automatic differentiation and doubles share one code path.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> ScaleSkewMatrix(const Scalar& a, const Scalar& b, const Scalar& c,
                                            const Scalar& rho, const Scalar& phi,
                                            const Scalar& lambda) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<Scalar, 3, 3> t;
  t << a, Scalar(0), Scalar(0),                              //
      b * sin(rho), b * cos(rho), Scalar(0),                 //
      c * sin(lambda), c * sin(phi) * cos(lambda), c * cos(phi) * cos(lambda);
  return t;
}

/// The calibration in the matrix-and-offset form MATLAB `magcal` and PX4 users know:
///     B_nT = A·(raw_nT − offset_nT − S·u),   A = T⁻¹ (lower-triangular).
struct MatrixOffsetForm {
  Eigen::Matrix3d a_matrix = Eigen::Matrix3d::Identity();    ///< soft-iron correction (1)
  Eigen::Vector3d offset_nT = Eigen::Vector3d::Zero();       ///< hard-iron offset (nT)
  Eigen::Matrix3Xd s_nT_per_unit = Eigen::Matrix3Xd(3, 0);  ///< 3×K time-varying bias (nT/unit)
};

/// The sensor error model with named fields. Value type; cheap to copy for small K.
struct SensorModel {
  double a = 1.0;       ///< x-axis scale factor (dimensionless, > 0)
  double b = 1.0;       ///< y-axis scale factor (dimensionless, > 0)
  double c = 1.0;       ///< z-axis scale factor (dimensionless, > 0)
  double rho = 0.0;     ///< non-orthogonality of y towards x (rad)
  double phi = 0.0;     ///< non-orthogonality of z towards y (rad)
  double lambda = 0.0;  ///< non-orthogonality of z towards x (rad)
  Eigen::Vector3d bias_nT = Eigen::Vector3d::Zero();  ///< constant (hard-iron) bias, sensor frame
  Eigen::Matrix3Xd s_nT_per_unit = Eigen::Matrix3Xd(3, 0);  ///< 3×K bias per channel unit

  /// The identity model (perfect sensor) with K channels whose S is zero.
  static SensorModel Identity(int num_channels = 0);

  int num_channels() const { return static_cast<int>(s_nT_per_unit.cols()); }
  int num_parameters() const { return NumParameters(num_channels()); }

  /// T (raw = T·B + offset).
  Eigen::Matrix3d ScaleSkew() const { return ScaleSkewMatrix(a, b, c, rho, phi, lambda); }
  /// A = T⁻¹, lower-triangular.
  Eigen::Matrix3d Correction() const;
  /// The total offset bias + S·u (nT) for channel values u (K).
  Eigen::Vector3d Offset(const Eigen::Ref<const Eigen::VectorXd>& u) const;

  /// Forward model: true field in the sensor frame (nT) and channel values -> raw reading (nT).
  Eigen::Vector3d Distort(const Eigen::Vector3d& b_sensor_nT,
                          const Eigen::Ref<const Eigen::VectorXd>& u) const;
  /// Inverse model: raw reading (nT) and channel values -> calibrated field (nT).
  Eigen::Vector3d Correct(const Eigen::Vector3d& raw_nT,
                          const Eigen::Ref<const Eigen::VectorXd>& u) const;

  /// Packed view (see `param`), length 9 + 3K.
  Eigen::VectorXd Pack() const;
  /// Inverse of Pack(); `p.size()` must be 9 + 3K for some K >= 0.
  static SensorModel Unpack(const Eigen::Ref<const Eigen::VectorXd>& p);

  MatrixOffsetForm ToMatrixOffset() const;
  /// From any invertible correction matrix A (e.g. MATLAB magcal's symmetric soft-iron matrix):
  /// T = A⁻¹ is factored as L·Q with L lower-triangular, positive diagonal, Q orthogonal; the
  /// rotation Q, which magnitudes cannot observe, is dropped. Throws InputError if A is singular
  /// or not finite.
  static SensorModel FromMatrixOffset(const MatrixOffsetForm& form);
  /// From a lower-triangular T with positive diagonal (throws InputError otherwise).
  static SensorModel FromScaleSkew(const Eigen::Matrix3d& t, const Eigen::Vector3d& bias_nT,
                                   const Eigen::Matrix3Xd& s_nT_per_unit);

  /// True if the invariants hold and the numbers are usable (sensor_model.cpp), else the reason.
  bool IsValid(std::string* why = nullptr) const;

  /// Parameter names for the packed view, e.g. "a", ..., "bias_x_nT", "s_x_i_px".
  static std::vector<std::string> ParameterNames(const std::vector<std::string>& channel_names);
};

}  // namespace magcal
