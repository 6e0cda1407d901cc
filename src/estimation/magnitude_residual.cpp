#include "magcal/estimation/magnitude_residual.h"

#include <cmath>
#include <limits>

namespace magcal {

MagnitudeResidual::MagnitudeResidual(const SensorModel& model)
    : k_(model.num_channels()),
      a_(model.a),
      b_(model.b),
      c_(model.c),
      s_rho_(std::sin(model.rho)),
      c_rho_(std::cos(model.rho)),
      s_phi_(std::sin(model.phi)),
      c_phi_(std::cos(model.phi)),
      s_lam_(std::sin(model.lambda)),
      c_lam_(std::cos(model.lambda)),
      a_matrix_(model.Correction()),
      bias_nT_(model.bias_nT),
      s_(model.s_nT_per_unit) {}

double MagnitudeResidual::Evaluate(const double* y_nT, const double* u, double ref_nT,
                                   double* jacobian) const {
  // z = y − bias − S·u
  double z0 = y_nT[0] - bias_nT_[0];
  double z1 = y_nT[1] - bias_nT_[1];
  double z2 = y_nT[2] - bias_nT_[2];
  for (int k = 0; k < k_; ++k) {
    const double* s = s_.data() + 3 * k;
    z0 -= s[0] * u[k];
    z1 -= s[1] * u[k];
    z2 -= s[2] * u[k];
  }
  // v = A·z with A lower-triangular.
  const Eigen::Matrix3d& A = a_matrix_;
  const double v0 = A(0, 0) * z0;
  const double v1 = A(1, 0) * z0 + A(1, 1) * z1;
  const double v2 = A(2, 0) * z0 + A(2, 1) * z1 + A(2, 2) * z2;
  const double norm = std::sqrt(v0 * v0 + v1 * v1 + v2 * v2);
  if (!(norm > 0)) return std::numeric_limits<double>::quiet_NaN();
  const double r = norm - ref_nT;
  if (jacobian == nullptr) return r;

  const double n0 = v0 / norm, n1 = v1 / norm, n2 = v2 / norm;
  // w = Aᵀ·n (Aᵀ upper-triangular).
  const double w0 = A(0, 0) * n0 + A(1, 0) * n1 + A(2, 0) * n2;
  const double w1 = A(1, 1) * n1 + A(2, 1) * n2;
  const double w2 = A(2, 2) * n2;
  // Rows of T: [a, 0, 0], b·[sρ, cρ, 0], c·[sλ, sφ·cλ, cφ·cλ]; ∂T/∂θ touches one row only.
  const double row1 = s_rho_ * v0 + c_rho_ * v1;
  const double row2 = s_lam_ * v0 + s_phi_ * c_lam_ * v1 + c_phi_ * c_lam_ * v2;
  jacobian[param::kA] = -w0 * v0;
  jacobian[param::kB] = -w1 * row1;
  jacobian[param::kC] = -w2 * row2;
  jacobian[param::kRho] = -w1 * b_ * (c_rho_ * v0 - s_rho_ * v1);
  jacobian[param::kPhi] = -w2 * c_ * (c_phi_ * c_lam_ * v1 - s_phi_ * c_lam_ * v2);
  jacobian[param::kLambda] = -w2 * c_ * (c_lam_ * v0 - s_phi_ * s_lam_ * v1 - c_phi_ * s_lam_ * v2);
  jacobian[param::kBiasX] = -w0;
  jacobian[param::kBiasY] = -w1;
  jacobian[param::kBiasZ] = -w2;
  for (int k = 0; k < k_; ++k) {
    double* j = jacobian + param::S(k, 0);
    j[0] = -w0 * u[k];
    j[1] = -w1 * u[k];
    j[2] = -w2 * u[k];
  }
  return r;
}

}  // namespace magcal
