#pragma once
// The magnitude residual of one sample and its analytic Jacobian.
//
//     r = |A·(y − c)| − R,   A = T⁻¹,   c = bias + S·u          (nT)
//
// Why this form: with y = T·B + c + ε and isotropic sensor noise ε, |A(y − c)| = |B + Aε| ≈
// |B| + nᵀAε (n = B/|B|), so r has (nearly) the same variance in every direction and at every
// field strength; least squares on r is then close to maximum likelihood. The algebraic residual
// |A(y − c)|² − R² used by the closed-form start weights each sample by ~2R, which biases the fit
// when R varies along an orbit.
//
// Jacobian (v = A·z = T⁻¹z with z = y − c, n = v/|v|, w = T⁻ᵀn = Aᵀn):
//     ∂r/∂θ_T = −wᵀ(∂T/∂θ_T)·v     for θ_T ∈ {a, b, c, ρ, φ, λ}
//     ∂r/∂bias = −wᵀ,   ∂r/∂S(:,k) = −wᵀ·u_k,   ∂r/∂R = −1.

#include <Eigen/Core>
#include <limits>

#include "magcal/core/sensor_model.h"

namespace magcal {

/// The shape part of the model at one parameter vector: the six parameters of T, their sines and
/// cosines and A = T⁻¹ (lower-triangular). Six sines/cosines and a triangular inverse; no
/// allocation, so the EKF can rebuild it at every sample.
struct MagnitudeShape {
  double b, c;
  double s_rho, c_rho, s_phi, c_phi, s_lam, c_lam;
  double a00, a10, a11, a20, a21, a22;  ///< A = T⁻¹, row-major lower triangle

  /// From the packed parameters `p` (SensorModel::Pack order; only the first six are read).
  /// False (and `out` untouched) if T is singular or not finite.
  static bool FromPacked(const double* p, MagnitudeShape* out);
};

/// The residual kernel, shared by the batch fit (MagnitudeResidual) and the on-board EKF: r =
/// |A·(y − bias − S·u)| − `ref_nT` for the packed parameters `p` (bias at param::kBiasX, S at
/// param::S) with `shape` built from the same `p`, raw reading `y_nT` (3, sensor frame) and the
/// `k_channels` channel values `u`. If `jacobian` is non-null it receives ∂r/∂p (9 + 3K), and
/// `w_norm2` (if non-null) |w|² = |Aᵀn|², the factor of the isotropic sensor-noise variance in
/// var(r). Returns NaN if A(y − c) is zero (the direction is undefined) or not finite.
double EvaluateMagnitudeResidual(const MagnitudeShape& shape, const double* p, int k_channels,
                                 const double* y_nT, const double* u, double ref_nT,
                                 double* jacobian, double* w_norm2 = nullptr);

/// Evaluates r and ∂r/∂p over the packed parameter vector p (SensorModel::Pack order) for a fixed
/// model. Construct once per model (it caches the shape and the packed parameters), then
/// evaluate per sample; allocates nothing per sample. Thread-safety: immutable after
/// construction, Evaluate() is const and may be called from many threads at once.
class MagnitudeResidual {
 public:
  /// A model whose T is singular or not finite (an LM trial step gone astray) is accepted:
  /// every residual is then NaN, which the fit rejects like any other failed step.
  explicit MagnitudeResidual(const SensorModel& model);

  int num_channels() const { return k_; }

  /// Residual (nT) of raw reading `y_nT` (3, sensor frame), channel values `u` (K, own units)
  /// against the reference magnitude `ref_nT`. If `jacobian` is non-null it receives the 9 + 3K
  /// partial derivatives ∂r/∂p (nT per parameter unit: nT, nT/rad, nT/(nT/unit)).
  /// Returns NaN if A(y − c) is exactly zero (the direction is undefined there).
  double Evaluate(const double* y_nT, const double* u, double ref_nT, double* jacobian) const {
    if (!valid_) return std::numeric_limits<double>::quiet_NaN();
    return EvaluateMagnitudeResidual(shape_, packed_.data(), k_, y_nT, u, ref_nT, jacobian);
  }

 private:
  int k_;
  bool valid_;
  MagnitudeShape shape_{};
  Eigen::VectorXd packed_;
};

}  // namespace magcal
