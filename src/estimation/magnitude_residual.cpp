#include "magcal/estimation/magnitude_residual.h"

#include <cmath>
#include <limits>

namespace magcal {

bool MagnitudeShape::FromPacked(const double* p, MagnitudeShape* out) {
  MagnitudeShape s;
  const double a = p[param::kA];
  s.b = p[param::kB];
  s.c = p[param::kC];
  s.s_rho = std::sin(p[param::kRho]);
  s.c_rho = std::cos(p[param::kRho]);
  s.s_phi = std::sin(p[param::kPhi]);
  s.c_phi = std::cos(p[param::kPhi]);
  s.s_lam = std::sin(p[param::kLambda]);
  s.c_lam = std::cos(p[param::kLambda]);
  // T's rows: [a, 0, 0], b·[sρ, cρ, 0], c·[sλ, sφ·cλ, cφ·cλ] (ScaleSkewMatrix).
  const double t00 = a, t10 = s.b * s.s_rho, t11 = s.b * s.c_rho;
  const double t20 = s.c * s.s_lam, t21 = s.c * s.s_phi * s.c_lam, t22 = s.c * s.c_phi * s.c_lam;
  const double det = t00 * t11 * t22;
  if (!(det != 0) || !std::isfinite(det)) return false;
  s.a00 = 1.0 / t00;
  s.a11 = 1.0 / t11;
  s.a22 = 1.0 / t22;
  s.a10 = -t10 * s.a00 * s.a11;
  s.a21 = -t21 * s.a11 * s.a22;
  s.a20 = (t10 * t21 - t20 * t11) / det;
  *out = s;
  return true;
}

double EvaluateMagnitudeResidual(const MagnitudeShape& s, const double* p, int k_channels,
                                 const double* y_nT, const double* u, double ref_nT,
                                 double* jacobian, double* w_norm2) {
  // z = y − bias − S·u
  double z0 = y_nT[0] - p[param::kBiasX];
  double z1 = y_nT[1] - p[param::kBiasY];
  double z2 = y_nT[2] - p[param::kBiasZ];
  for (int k = 0; k < k_channels; ++k) {
    const double* sk = p + param::S(k, 0);
    z0 -= sk[0] * u[k];
    z1 -= sk[1] * u[k];
    z2 -= sk[2] * u[k];
  }
  // v = A·z with A lower-triangular.
  const double v0 = s.a00 * z0;
  const double v1 = s.a10 * z0 + s.a11 * z1;
  const double v2 = s.a20 * z0 + s.a21 * z1 + s.a22 * z2;
  const double norm = std::sqrt(v0 * v0 + v1 * v1 + v2 * v2);
  if (!(norm > 0) || !std::isfinite(norm)) return std::numeric_limits<double>::quiet_NaN();
  const double r = norm - ref_nT;
  if (jacobian == nullptr && w_norm2 == nullptr) return r;

  const double n0 = v0 / norm, n1 = v1 / norm, n2 = v2 / norm;
  // w = Aᵀ·n (Aᵀ upper-triangular).
  const double w0 = s.a00 * n0 + s.a10 * n1 + s.a20 * n2;
  const double w1 = s.a11 * n1 + s.a21 * n2;
  const double w2 = s.a22 * n2;
  if (w_norm2 != nullptr) *w_norm2 = w0 * w0 + w1 * w1 + w2 * w2;
  if (jacobian == nullptr) return r;
  // ∂T/∂θ touches one row of T only; row i of T·v's derivative, dotted with w.
  const double row1 = s.s_rho * v0 + s.c_rho * v1;
  const double row2 = s.s_lam * v0 + s.s_phi * s.c_lam * v1 + s.c_phi * s.c_lam * v2;
  jacobian[param::kA] = -w0 * v0;
  jacobian[param::kB] = -w1 * row1;
  jacobian[param::kC] = -w2 * row2;
  jacobian[param::kRho] = -w1 * s.b * (s.c_rho * v0 - s.s_rho * v1);
  jacobian[param::kPhi] = -w2 * s.c * (s.c_phi * s.c_lam * v1 - s.s_phi * s.c_lam * v2);
  jacobian[param::kLambda] =
      -w2 * s.c * (s.c_lam * v0 - s.s_phi * s.s_lam * v1 - s.c_phi * s.s_lam * v2);
  jacobian[param::kBiasX] = -w0;
  jacobian[param::kBiasY] = -w1;
  jacobian[param::kBiasZ] = -w2;
  for (int k = 0; k < k_channels; ++k) {
    double* j = jacobian + param::S(k, 0);
    j[0] = -w0 * u[k];
    j[1] = -w1 * u[k];
    j[2] = -w2 * u[k];
  }
  return r;
}

MagnitudeResidual::MagnitudeResidual(const SensorModel& model)
    : k_(model.num_channels()), packed_(model.Pack()) {
  valid_ = MagnitudeShape::FromPacked(packed_.data(), &shape_);
}

}  // namespace magcal
