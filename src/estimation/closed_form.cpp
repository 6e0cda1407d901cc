#include "magcal/estimation/closed_form.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <vector>

#include "closed_form_detail.h"

namespace magcal {

bool ReverseCholesky(const Eigen::Matrix3d& m, Eigen::Matrix3d* a_lower) {
  // With J the exchange matrix: JMJ = L'L'ᵀ (ordinary Cholesky), so M = (JL'J)(JL'J)ᵀ = AᵀA with
  // A = (JL'J)ᵀ = J·L'ᵀ·J, lower-triangular with a positive diagonal.
  Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
  j(0, 2) = j(1, 1) = j(2, 0) = 1.0;
  Eigen::LLT<Eigen::Matrix3d> llt(j * m * j);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix3d l = llt.matrixL();
  if (!(l.diagonal().minCoeff() > 0) || !l.allFinite()) return false;
  Eigen::Matrix3d a = j * l.transpose() * j;
  a(0, 1) = a(0, 2) = a(1, 2) = 0.0;  // exactly lower-triangular
  *a_lower = a;
  return true;
}

namespace estimation_detail {
namespace {

enum class MatrixForm { kIdentity, kDiagonal, kFull };

}  // namespace

Eigen::Index ClosedFormStride(Eigen::Index n_selected, ModelLevel level, int num_channels,
                              Eigen::Index max_samples) {
  // At least kClosedFormSamplesPerUnknown samples per unknown of the linear system.
  const int k = num_channels;
  const int n_unknowns = 9 + (level == ModelLevel::kFull ? 4 * k + k * (k + 1) / 2 : 0);
  const Eigen::Index target =
      std::max<Eigen::Index>(max_samples, kClosedFormSamplesPerUnknown * n_unknowns);
  return std::max<Eigen::Index>(1, (n_selected + target - 1) / target);
}

ClosedFormResult ClosedFormOnSelection(const Dataset& data, ModelLevel level,
                                       ReferenceMode reference, Eigen::Index max_samples,
                                       const SampleSelection& selection) {
  ClosedFormResult out;
  const int k = data.num_channels();
  out.model = SensorModel::Identity(k);
  const MatrixForm form = level == ModelLevel::kBias        ? MatrixForm::kIdentity
                          : level == ModelLevel::kBiasScale ? MatrixForm::kDiagonal
                                                            : MatrixForm::kFull;
  const bool with_s = level == ModelLevel::kFull && k > 0;
  const bool unknown_ref = reference == ReferenceMode::kUnknownConstant;
  const bool use_ref = !unknown_ref && data.has_reference();
  if (!unknown_ref && !use_ref) {
    out.message = "no reference magnitude given";
    return out;
  }

  // Deterministic subsample of the selected samples.
  const Eigen::Index n = data.size();
  Eigen::Index n_sel = 0;
  for (Eigen::Index i = 0; i < n; ++i) n_sel += selection.Uses(i) ? 1 : 0;
  const Eigen::Index stride = ClosedFormStride(n_sel, level, k, max_samples);
  std::vector<Eigen::Index> idx;
  idx.reserve(static_cast<std::size_t>(n_sel / stride + 1));
  for (Eigen::Index i = 0, c = 0; i < n; ++i) {
    if (!selection.Uses(i)) continue;
    if (c++ % stride == 0) idx.push_back(i);
  }
  const Eigen::Index ns = static_cast<Eigen::Index>(idx.size());
  out.samples_used = ns;

  // Centring and scaling: ỹ = (y − ȳ)/s_y, ũ_k = (u_k − ū_k)/s_k, R̃ = R/s_y.
  Eigen::Vector3d y_mean = Eigen::Vector3d::Zero();
  Eigen::VectorXd u_mean = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i : idx) {
    y_mean += data.raw_nT.col(i);
    if (k > 0) u_mean += data.aux.col(i);
  }
  if (ns == 0) {
    out.message = "no samples";
    return out;
  }
  y_mean /= static_cast<double>(ns);
  u_mean /= static_cast<double>(ns);
  double y_ms = 0.0;
  Eigen::VectorXd u_ms = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i : idx) {
    y_ms += (data.raw_nT.col(i) - y_mean).squaredNorm();
    if (k > 0) u_ms += (data.aux.col(i) - u_mean).cwiseAbs2();
  }
  const double s_y = std::sqrt(y_ms / static_cast<double>(ns));
  if (!(s_y > 0)) {
    out.message = "the magnetometer readings never change";
    return out;
  }
  Eigen::VectorXd s_u(k);
  for (int c = 0; c < k; ++c) {
    s_u[c] = std::sqrt(u_ms[c] / static_cast<double>(ns));
    if (!(s_u[c] > 0)) s_u[c] = 1.0;  // an unexcited channel: its column is zero (see below)
  }

  // Columns: M terms, Mb (3), MS (3K), SᵀMb (K), SᵀMS (K(K+1)/2); the intercept bᵀMb is implicit.
  const int n_m = form == MatrixForm::kIdentity ? 0 : form == MatrixForm::kDiagonal ? 3 : 6;
  const int n_ms = with_s ? 3 * k : 0;
  const int n_smb = with_s ? k : 0;
  const int n_sms = with_s ? k * (k + 1) / 2 : 0;
  const int m = n_m + 3 + n_ms + n_smb + n_sms;
  if (ns < m + 1) {
    out.message = "fewer samples than unknowns of the linear start";
    return out;
  }
  // The linear system, in scaled units, one equation per sample with an intercept β:
  //     φᵢᵀθ + β = tᵢ,  weighted by ωᵢ = (R̄²/R̃ᵢ²)² (unknown R: 1),
  // the intercept removed by weighted centring (TWOSTEP), the centred normal matrix scaled to
  // unit diagonal and solved by a truncated eigen-decomposition (the nuisance products SᵀMS can
  // be exactly collinear, e.g. two panels never lit together: u₁u₂ ≡ 0).
  //  * kIdentity (M = I): φ = −2ỹ, t = R̃² − |ỹ|² (unknown R: t = −|ỹ|², β = |c̃|² − R̃²).
  //  * otherwise M is normalised to trace 1 (an affine constraint on M only, so no nuisance
  //    term can absorb the scale): with M₂₂ = 1 − M₀₀ − M₁₁, φ = [ỹ₀² − ỹ₂², ỹ₁² − ỹ₂², 2ỹ₀ỹ₁,
  //    2ỹ₀ỹ₂, 2ỹ₁ỹ₂, −2ỹ (Mb), −2ỹũ_k (MS), 2ũ_k (SᵀMb), ũ_kũ_l (SᵀMS), −R̃² (if R varies)],
  //    t = −ỹ₂². The scale κ of M = κ·M_n then follows from a one-parameter least-squares fit of
  //    κ·(ỹ − c̃)ᵀM_n(ỹ − c̃) to R̃², which holds whether R varies or not.
  const bool identity = form == MatrixForm::kIdentity;
  Eigen::VectorXd ref2(ns);
  double ref2_mean = 0.0;
  for (Eigen::Index r = 0; r < ns; ++r) {
    const double ref = unknown_ref ? 1.0 : data.ref_nT[idx[static_cast<std::size_t>(r)]] / s_y;
    ref2[r] = ref * ref;
    ref2_mean += ref * ref;
  }
  ref2_mean /= static_cast<double>(ns);
  const bool with_zeta =
      !identity && !unknown_ref && (ref2.maxCoeff() - ref2.minCoeff()) > 1e-9 * ref2_mean;
  const int m_all = (identity ? 0 : (form == MatrixForm::kDiagonal ? 2 : 5)) + 3 + n_ms + n_smb +
                    n_sms + (with_zeta ? 1 : 0);
  (void)m;
  Eigen::MatrixXd x(ns, m_all);
  Eigen::VectorXd t(ns), omega(ns);
  Eigen::VectorXd ut(k);
  std::vector<Eigen::Vector3d> ys(static_cast<std::size_t>(ns));
  Eigen::MatrixXd us(k, ns);
  for (Eigen::Index r = 0; r < ns; ++r) {
    const Eigen::Index i = idx[static_cast<std::size_t>(r)];
    const Eigen::Vector3d y = (data.raw_nT.col(i) - y_mean) / s_y;
    for (int c = 0; c < k; ++c) ut[c] = (data.aux(c, i) - u_mean[c]) / s_u[c];
    ys[static_cast<std::size_t>(r)] = y;
    if (k > 0) us.col(r) = ut;
    const double w = unknown_ref ? 1.0 : ref2_mean / ref2[r];
    omega[r] = w * w;
    int col = 0;
    if (!identity) {
      x(r, col++) = y[0] * y[0] - y[2] * y[2];
      x(r, col++) = y[1] * y[1] - y[2] * y[2];
    }
    if (form == MatrixForm::kFull) {
      x(r, col++) = 2 * y[0] * y[1];
      x(r, col++) = 2 * y[0] * y[2];
      x(r, col++) = 2 * y[1] * y[2];
    }
    for (int a = 0; a < 3; ++a) x(r, col++) = -2 * y[a];
    if (with_s) {
      for (int c = 0; c < k; ++c) {
        for (int a = 0; a < 3; ++a) x(r, col++) = -2 * y[a] * ut[c];
      }
      for (int c = 0; c < k; ++c) x(r, col++) = 2 * ut[c];
      for (int c = 0; c < k; ++c) {
        for (int l = c; l < k; ++l) x(r, col++) = (c == l ? 1.0 : 2.0) * ut[c] * ut[l];
      }
    }
    if (with_zeta) x(r, col++) = -ref2[r];
    if (identity) {
      t[r] = (unknown_ref ? 0.0 : ref2[r]) - y.squaredNorm();
    } else {
      t[r] = -y[2] * y[2];
    }
  }
  // Weighted centring eliminates β.
  const double omega_sum = omega.sum();
  const Eigen::RowVectorXd x_mean = (omega.transpose() * x) / omega_sum;
  const double t_mean = omega.dot(t) / omega_sum;
  x.rowwise() -= x_mean;
  t.array() -= t_mean;
  const Eigen::VectorXd sqrt_omega = omega.cwiseSqrt();
  x.array().colwise() *= sqrt_omega.array();
  t.array() *= sqrt_omega.array();
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(m_all, m_all);
  g.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());
  g = g.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd rhs = x.transpose() * t;
  const Eigen::VectorXd d = g.diagonal().cwiseSqrt();
  if (!(d.head(identity ? 3 : m_all - n_smb - n_sms - (with_zeta ? 1 : 0)).minCoeff() > 0)) {
    out.message = "the linear start is singular (a column of the design never changes)";
    return out;
  }
  const Eigen::VectorXd d_inv = d.unaryExpr([](double v) { return v > 0 ? 1.0 / v : 0.0; });
  const Eigen::MatrixXd gs = d_inv.asDiagonal() * g * d_inv.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> geig(gs);
  if (geig.info() != Eigen::Success) {
    out.message = "the linear start could not be solved";
    return out;
  }
  const Eigen::VectorXd gev = geig.eigenvalues();
  const double cutoff = 1e-12 * gev.maxCoeff();
  Eigen::VectorXd gev_inv(m_all);
  for (int j = 0; j < m_all; ++j) gev_inv[j] = gev[j] > cutoff ? 1.0 / gev[j] : 0.0;
  const Eigen::VectorXd theta =
      d_inv.asDiagonal() *
      (geig.eigenvectors() *
       (gev_inv.asDiagonal() * (geig.eigenvectors().transpose() * (d_inv.asDiagonal() * rhs))));
  if (!theta.allFinite()) {
    out.message = "the linear start is singular";
    return out;
  }
  const double intercept = t_mean - x_mean.dot(theta);

  Eigen::Matrix3d mm = Eigen::Matrix3d::Identity();
  int col = 0;
  if (!identity) {
    mm.setZero();
    mm(0, 0) = theta[col++];
    mm(1, 1) = theta[col++];
    mm(2, 2) = 1.0 - mm(0, 0) - mm(1, 1);
    if (form == MatrixForm::kFull) {
      mm(0, 1) = mm(1, 0) = theta[col++];
      mm(0, 2) = mm(2, 0) = theta[col++];
      mm(1, 2) = mm(2, 1) = theta[col++];
    }
  }
  const Eigen::Vector3d mb = theta.segment<3>(col);
  col += 3;
  Eigen::Matrix3Xd ms = Eigen::Matrix3Xd::Zero(3, k);
  if (with_s) {
    for (int c = 0; c < k; ++c) ms.col(c) = theta.segment<3>(col + 3 * c);
  }
  Eigen::Vector3d c0 = mb;
  Eigen::Matrix3Xd s_scaled = ms;
  if (!identity) {
    // b̃ = M_n⁻¹(M_n b̃), S̃ = M_n⁻¹(M_n S̃).
    Eigen::FullPivLU<Eigen::Matrix3d> lu(mm);
    if (!lu.isInvertible()) {
      out.message = "the linear start gave a singular matrix M";
      return out;
    }
    c0 = lu.solve(mb);
    if (with_s) s_scaled = lu.solve(ms);
  }

  // Positive definiteness of M (scaled units).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mm);
  Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev.minCoeff() > 1e-9 * std::abs(ev.maxCoeff())) || !(ev.maxCoeff() > 0)) {
    out.positive_definite = false;
    if (!(ev.maxCoeff() > 0)) {
      out.message = "the linear start gave a matrix M with no positive eigenvalue";
      return out;
    }
    ev = ev.cwiseMax(1e-3 * ev.maxCoeff());
    mm = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
    out.message = "the linear start's M was not positive definite; eigenvalues were clamped";
  }
  if (!identity) {
    // Scale κ: minimise Σω(κ·qᵢ − R̃ᵢ²)² with qᵢ = z̃ᵢᵀM_n z̃ᵢ.
    double num = 0.0, den = 0.0;
    for (Eigen::Index r = 0; r < ns; ++r) {
      Eigen::Vector3d z = ys[static_cast<std::size_t>(r)] - c0;
      if (with_s) z -= s_scaled * us.col(r);
      const double q = z.dot(mm * z);
      num += omega[r] * q * ref2[r];
      den += omega[r] * q * q;
    }
    if (!(den > 0 && num > 0)) {
      out.message = "the linear start could not fix the scale of M";
      return out;
    }
    mm *= num / den;
  }

  Eigen::Matrix3d a_scaled;
  if (!ReverseCholesky(mm, &a_scaled)) {
    out.message = "the linear start's M could not be factored";
    return out;
  }
  // Back to physical units. Given R: A = Ã. Unknown R: A' = Ã/s_y with |A'(y − c)| = 1.
  Eigen::Matrix3d t_mat =
      a_scaled.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  double reference_out_nT = 0.0;
  if (unknown_ref) {
    if (form == MatrixForm::kIdentity) {
      const double r2 = c0.squaredNorm() - intercept;
      if (!(r2 > 0)) {
        out.message = "the linear start gave a negative squared field magnitude";
        return out;
      }
      reference_out_nT = s_y * std::sqrt(r2);
    } else {
      t_mat *= s_y;  // T' = (Ã/s_y)⁻¹
      reference_out_nT = t_mat(0, 0);
      t_mat /= reference_out_nT;  // convention a = 1
    }
  }
  t_mat(0, 1) = t_mat(0, 2) = t_mat(1, 2) = 0.0;
  Eigen::Matrix3Xd s_phys(3, k);
  for (int c = 0; c < k; ++c) s_phys.col(c) = s_y * s_scaled.col(c) / s_u[c];
  Eigen::Vector3d bias = y_mean + s_y * c0;
  if (k > 0) bias -= s_phys * u_mean;
  if (!t_mat.allFinite() || !bias.allFinite() || !s_phys.allFinite() ||
      !(t_mat.diagonal().minCoeff() > 0)) {
    out.message = "the linear start is not finite";
    return out;
  }
  out.model = SensorModel::FromScaleSkew(t_mat, bias, s_phys);
  out.reference_nT = reference_out_nT;
  out.ok = true;
  return out;
}

}  // namespace estimation_detail

ClosedFormResult ClosedFormStart(const Dataset& data, ModelLevel level, ReferenceMode reference,
                                 Eigen::Index max_samples) {
  return estimation_detail::ClosedFormOnSelection(data, level, reference,
                                                  std::max<Eigen::Index>(1, max_samples), {});
}

}  // namespace magcal
