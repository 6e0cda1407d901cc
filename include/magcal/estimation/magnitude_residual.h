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

#include "magcal/core/sensor_model.h"

namespace magcal {

/// Evaluates r and ∂r/∂p over the packed parameter vector p (SensorModel::Pack order) for a fixed
/// model. Construct once per model (it caches T, A and the sines and cosines), then evaluate per
/// sample; allocates nothing per sample. Thread-safety: immutable after construction, Evaluate()
/// is const and may be called from many threads at once.
class MagnitudeResidual {
 public:
  explicit MagnitudeResidual(const SensorModel& model);

  int num_channels() const { return k_; }

  /// Residual (nT) of raw reading `y_nT` (3, sensor frame), channel values `u` (K, own units)
  /// against the reference magnitude `ref_nT`. If `jacobian` is non-null it receives the 9 + 3K
  /// partial derivatives ∂r/∂p (nT per parameter unit: nT, nT/rad, nT/(nT/unit)).
  /// Returns NaN if A(y − c) is exactly zero (the direction is undefined there).
  double Evaluate(const double* y_nT, const double* u, double ref_nT, double* jacobian) const;

 private:
  int k_;
  double a_, b_, c_;
  double s_rho_, c_rho_, s_phi_, c_phi_, s_lam_, c_lam_;
  Eigen::Matrix3d a_matrix_;  // A = T⁻¹ (lower-triangular)
  Eigen::Vector3d bias_nT_;
  Eigen::Matrix3Xd s_;
};

}  // namespace magcal
