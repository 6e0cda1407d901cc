#include "magcal/estimation/closed_form.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "closed_form_detail.h"
#include "magcal/core/huge_pages.h"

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

/// Centring and scaling: ỹ = (y − ȳ)/s_y, ũ_k = (u_k − ū_k)/s_k, R̃ = R/s_y.
struct Normalisation {
  Eigen::Vector3d y_mean;
  Eigen::VectorXd u_mean, s_u;
  double s_y = 0.0;
};

/// False (with the reason in `message`) if the readings never change.
bool Normalise(const DatasetView& data, const std::vector<Eigen::Index>& idx, Normalisation* nm,
               std::string* message) {
  const int k = data.num_channels();
  const double ns = static_cast<double>(idx.size());
  nm->y_mean = Eigen::Vector3d::Zero();
  nm->u_mean = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i : idx) {
    nm->y_mean += data.raw_nT.col(i);
    if (k > 0) nm->u_mean += data.aux.col(i);
  }
  nm->y_mean /= ns;
  nm->u_mean /= ns;
  double y_ms = 0.0;
  Eigen::VectorXd u_ms = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i : idx) {
    y_ms += (data.raw_nT.col(i) - nm->y_mean).squaredNorm();
    if (k > 0) u_ms += (data.aux.col(i) - nm->u_mean).cwiseAbs2();
  }
  nm->s_y = std::sqrt(y_ms / ns);
  if (!(nm->s_y > 0)) {
    *message = "the magnetometer readings never change";
    return false;
  }
  nm->s_u.resize(k);
  for (int c = 0; c < k; ++c) {
    nm->s_u[c] = std::sqrt(u_ms[c] / ns);
    if (!(nm->s_u[c] > 0)) nm->s_u[c] = 1.0;  // an unexcited channel: its column is zero
  }
  return true;
}

/// The design of the linear system in scaled units, one equation per sample with an intercept β:
///     φᵢᵀθ + β = tᵢ,  weighted by ωᵢ = (R̄²/R̃ᵢ²)² (unknown R: 1).
///  * kIdentity (M = I): φ = −2ỹ, t = R̃² − |ỹ|² (unknown R: t = −|ỹ|², β = |c̃|² − R̃²).
///  * otherwise M is normalised to trace 1 (an affine constraint on M only, so no nuisance
///    term can absorb the scale): with M₂₂ = 1 − M₀₀ − M₁₁, φ = [ỹ₀² − ỹ₂², ỹ₁² − ỹ₂², 2ỹ₀ỹ₁,
///    2ỹ₀ỹ₂, 2ỹ₁ỹ₂, −2ỹ (Mb), −2ỹũ_k (MS), 2ũ_k (SᵀMb), ũ_kũ_l (SᵀMS), −R̃² (if R varies)],
///    t = −ỹ₂². The scale κ of M = κ·M_n then follows from a one-parameter least-squares fit of
///    κ·(ỹ − c̃)ᵀM_n(ỹ − c̃) to R̃², which holds whether R varies or not.
struct Design {
  Eigen::MatrixXd x;                ///< ns × m_all
  Eigen::VectorXd t, omega, ref2;   ///< ns
  std::vector<Eigen::Vector3d> ys;  ///< ỹ per row
  Eigen::MatrixXd us;               ///< ũ, K × ns
  int n_nuisance = 0;               ///< trailing columns SᵀMb, SᵀMS, ζ (may be collinear)
};

Design BuildDesign(const DatasetView& data, const std::vector<Eigen::Index>& idx,
                   const Normalisation& nm, const LinearSetup& ls) {
  const int k = data.num_channels();
  const Eigen::Index ns = static_cast<Eigen::Index>(idx.size());
  const bool identity = ls.identity();
  Design ds;
  ds.ref2.resize(ns);
  double ref2_mean = 0.0;
  for (Eigen::Index r = 0; r < ns; ++r) {
    const double ref =
        ls.unknown_ref ? 1.0 : data.ref_nT[idx[static_cast<std::size_t>(r)]] / nm.s_y;
    ds.ref2[r] = ref * ref;
    ref2_mean += ref * ref;
  }
  ref2_mean /= static_cast<double>(ns);
  const bool with_zeta =
      !identity && !ls.unknown_ref && (ds.ref2.maxCoeff() - ds.ref2.minCoeff()) > 1e-9 * ref2_mean;
  const int n_ms = ls.with_s ? 3 * k : 0;
  const int n_smb = ls.with_s ? k : 0;
  const int n_sms = ls.with_s ? k * (k + 1) / 2 : 0;
  ds.n_nuisance = n_smb + n_sms + (with_zeta ? 1 : 0);
  const int m_all =
      (identity ? 0 : (ls.form == MatrixForm::kDiagonal ? 2 : 5)) + 3 + n_ms + ds.n_nuisance;
  ds.x.resize(ns, m_all);
  PrepareForWrite(ds.x);  // written in full below: mapped in at once (core/huge_pages.h)
  ds.t.resize(ns);
  ds.omega.resize(ns);
  ds.ys.resize(static_cast<std::size_t>(ns));
  ds.us.resize(k, ns);
  Eigen::VectorXd ut(k);
  for (Eigen::Index r = 0; r < ns; ++r) {
    const Eigen::Index i = idx[static_cast<std::size_t>(r)];
    const Eigen::Vector3d y = (data.raw_nT.col(i) - nm.y_mean) / nm.s_y;
    for (int c = 0; c < k; ++c) ut[c] = (data.aux(c, i) - nm.u_mean[c]) / nm.s_u[c];
    ds.ys[static_cast<std::size_t>(r)] = y;
    if (k > 0) ds.us.col(r) = ut;
    const double w = ls.unknown_ref ? 1.0 : ref2_mean / ds.ref2[r];
    ds.omega[r] = w * w;
    int col = 0;
    if (!identity) {
      ds.x(r, col++) = y[0] * y[0] - y[2] * y[2];
      ds.x(r, col++) = y[1] * y[1] - y[2] * y[2];
    }
    if (ls.form == MatrixForm::kFull) {
      ds.x(r, col++) = 2 * y[0] * y[1];
      ds.x(r, col++) = 2 * y[0] * y[2];
      ds.x(r, col++) = 2 * y[1] * y[2];
    }
    for (int a = 0; a < 3; ++a) ds.x(r, col++) = -2 * y[a];
    if (ls.with_s) {
      for (int c = 0; c < k; ++c) {
        for (int a = 0; a < 3; ++a) ds.x(r, col++) = -2 * y[a] * ut[c];
      }
      for (int c = 0; c < k; ++c) ds.x(r, col++) = 2 * ut[c];
      for (int c = 0; c < k; ++c) {
        for (int l = c; l < k; ++l) ds.x(r, col++) = (c == l ? 1.0 : 2.0) * ut[c] * ut[l];
      }
    }
    if (with_zeta) ds.x(r, col++) = -ds.ref2[r];
    ds.t[r] = identity ? (ls.unknown_ref ? 0.0 : ds.ref2[r]) - y.squaredNorm() : -y[2] * y[2];
  }
  return ds;
}

/// Solves the design: the intercept removed by weighted centring (TWOSTEP), the centred normal
/// matrix scaled to unit diagonal and solved by a truncated eigen-decomposition (the nuisance
/// products SᵀMS can be exactly collinear, e.g. two panels never lit together: u₁u₂ ≡ 0).
/// Returns false with the reason in `message`; `x` and `t` are consumed.
bool SolveDesign(Design* ds, bool identity, Eigen::VectorXd* theta, double* intercept,
                 std::string* message) {
  Eigen::MatrixXd& x = ds->x;
  Eigen::VectorXd& t = ds->t;
  const Eigen::VectorXd& omega = ds->omega;
  const Eigen::Index m_all = x.cols();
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
  if (!(d.head(identity ? 3 : m_all - ds->n_nuisance).minCoeff() > 0)) {
    *message = "the linear start is singular (a column of the design never changes)";
    return false;
  }
  const Eigen::VectorXd d_inv = d.unaryExpr([](double v) { return v > 0 ? 1.0 / v : 0.0; });
  const Eigen::MatrixXd gs = d_inv.asDiagonal() * g * d_inv.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> geig(gs);
  if (geig.info() != Eigen::Success) {
    *message = "the linear start could not be solved";
    return false;
  }
  const Eigen::VectorXd gev = geig.eigenvalues();
  const double cutoff = 1e-12 * gev.maxCoeff();
  Eigen::VectorXd gev_inv(m_all);
  for (Eigen::Index j = 0; j < m_all; ++j) gev_inv[j] = gev[j] > cutoff ? 1.0 / gev[j] : 0.0;
  *theta = d_inv.asDiagonal() *
           (geig.eigenvectors() * (gev_inv.asDiagonal() *
                                   (geig.eigenvectors().transpose() * (d_inv.asDiagonal() * rhs))));
  if (!theta->allFinite()) {
    *message = "the linear start is singular";
    return false;
  }
  *intercept = t_mean - x_mean.dot(*theta);
  return true;
}

/// The solution in scaled units: M_n (or M after κ), the centre c̃ and S̃.
struct ScaledShape {
  Eigen::Matrix3d mm = Eigen::Matrix3d::Identity();
  Eigen::Vector3d c0 = Eigen::Vector3d::Zero();
  Eigen::Matrix3Xd s_scaled;
};

/// M_n, b̃ = M_n⁻¹(M_n b̃) and S̃ = M_n⁻¹(M_n S̃) from θ.
bool UnpackTheta(const Eigen::VectorXd& theta, const LinearSetup& ls, int k, ScaledShape* sh,
                 std::string* message) {
  int col = 0;
  if (!ls.identity()) {
    sh->mm.setZero();
    sh->mm(0, 0) = theta[col++];
    sh->mm(1, 1) = theta[col++];
    sh->mm(2, 2) = 1.0 - sh->mm(0, 0) - sh->mm(1, 1);
    if (ls.form == MatrixForm::kFull) {
      sh->mm(0, 1) = sh->mm(1, 0) = theta[col++];
      sh->mm(0, 2) = sh->mm(2, 0) = theta[col++];
      sh->mm(1, 2) = sh->mm(2, 1) = theta[col++];
    }
  }
  const Eigen::Vector3d mb = theta.segment<3>(col);
  col += 3;
  Eigen::Matrix3Xd ms = Eigen::Matrix3Xd::Zero(3, k);
  if (ls.with_s) {
    for (int c = 0; c < k; ++c) ms.col(c) = theta.segment<3>(col + 3 * c);
  }
  sh->c0 = mb;
  sh->s_scaled = ms;
  if (!ls.identity()) {
    Eigen::FullPivLU<Eigen::Matrix3d> lu(sh->mm);
    if (!lu.isInvertible()) {
      *message = "the linear start gave a singular matrix M";
      return false;
    }
    sh->c0 = lu.solve(mb);
    if (ls.with_s) sh->s_scaled = lu.solve(ms);
  }
  return true;
}

/// Positive definiteness of M (clamping its eigenvalues if needed) and the scale κ: minimise
/// Σω(κ·qᵢ − R̃ᵢ²)² with qᵢ = z̃ᵢᵀM_n z̃ᵢ.
bool FixDefinitenessAndScale(const Design& ds, const LinearSetup& ls, ScaledShape* sh,
                             ClosedFormResult* out) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(sh->mm);
  Eigen::Vector3d ev = eig.eigenvalues();
  if (!(ev.minCoeff() > 1e-9 * std::abs(ev.maxCoeff())) || !(ev.maxCoeff() > 0)) {
    out->positive_definite = false;
    if (!(ev.maxCoeff() > 0)) {
      out->message = "the linear start gave a matrix M with no positive eigenvalue";
      return false;
    }
    ev = ev.cwiseMax(1e-3 * ev.maxCoeff());
    sh->mm = eig.eigenvectors() * ev.asDiagonal() * eig.eigenvectors().transpose();
    out->message = "the linear start's M was not positive definite; eigenvalues were clamped";
  }
  if (ls.identity()) return true;
  double num = 0.0, den = 0.0;
  for (Eigen::Index r = 0; r < ds.omega.size(); ++r) {
    Eigen::Vector3d z = ds.ys[static_cast<std::size_t>(r)] - sh->c0;
    if (ls.with_s) z -= sh->s_scaled * ds.us.col(r);
    const double q = z.dot(sh->mm * z);
    num += ds.omega[r] * q * ds.ref2[r];
    den += ds.omega[r] * q * q;
  }
  if (!(den > 0 && num > 0)) {
    out->message = "the linear start could not fix the scale of M";
    return false;
  }
  sh->mm *= num / den;
  return true;
}

/// Back to physical units. Given R: A = Ã. Unknown R: A' = Ã/s_y with |A'(y − c)| = 1, then the
/// convention a = 1 (kIdentity with unknown R keeps T = I and estimates R from the intercept).
bool ToPhysical(const ScaledShape& sh, const Normalisation& nm, const LinearSetup& ls,
                double intercept, int k, ClosedFormResult* out) {
  Eigen::Matrix3d a_scaled;
  if (!ReverseCholesky(sh.mm, &a_scaled)) {
    out->message = "the linear start's M could not be factored";
    return false;
  }
  Eigen::Matrix3d t_mat =
      a_scaled.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
  double reference_out_nT = 0.0;
  if (ls.unknown_ref) {
    if (ls.identity()) {
      const double r2 = sh.c0.squaredNorm() - intercept;
      if (!(r2 > 0)) {
        out->message = "the linear start gave a negative squared field magnitude";
        return false;
      }
      reference_out_nT = nm.s_y * std::sqrt(r2);
    } else {
      t_mat *= nm.s_y;  // T' = (Ã/s_y)⁻¹
      reference_out_nT = t_mat(0, 0);
      t_mat /= reference_out_nT;  // convention a = 1
    }
  }
  t_mat(0, 1) = t_mat(0, 2) = t_mat(1, 2) = 0.0;
  Eigen::Matrix3Xd s_phys(3, k);
  for (int c = 0; c < k; ++c) s_phys.col(c) = nm.s_y * sh.s_scaled.col(c) / nm.s_u[c];
  Eigen::Vector3d bias = nm.y_mean + nm.s_y * sh.c0;
  if (k > 0) bias -= s_phys * nm.u_mean;
  if (!t_mat.allFinite() || !bias.allFinite() || !s_phys.allFinite() ||
      !(t_mat.diagonal().minCoeff() > 0)) {
    out->message = "the linear start is not finite";
    return false;
  }
  out->model = SensorModel::FromScaleSkew(t_mat, bias, s_phys);
  out->reference_nT = reference_out_nT;
  return true;
}

}  // namespace

Eigen::Index ClosedFormStride(Eigen::Index n_selected, ModelLevel level, int num_channels,
                              Eigen::Index max_samples) {
  // At least kClosedFormSamplesPerUnknown samples per unknown of the linear system.
  const int k = num_channels;
  const bool quadratic = k <= kClosedFormMaxQuadraticChannels;
  const int n_unknowns =
      9 + (level == ModelLevel::kFull ? 4 * k + (quadratic ? k * (k + 1) / 2 : 0) : 0);
  const Eigen::Index target =
      std::max<Eigen::Index>(max_samples, kClosedFormSamplesPerUnknown * n_unknowns);
  return std::max<Eigen::Index>(1, (n_selected + target - 1) / target);
}

std::vector<Eigen::Index> SubsampleIndices(const DatasetView& data, ModelLevel level,
                                           Eigen::Index max_samples,
                                           const SampleSelection& selection) {
  const int k = data.num_channels();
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
  return idx;
}

namespace {

/// The second stage of the start for many channels: Gauss–Newton on [bias, S] of `start` (shape
/// held) over the rows `idx`, r = |A(y − b − S·u)| − R, ∂r/∂b = −wᵀ, ∂r/∂S(:,c) = −u_c·wᵀ with
/// w = Aᵀv/|v|. A few steps: the residual is nearly linear in them (|S·u| ≪ |B|).
void RefineBiasAndS(const DatasetView& data, const std::vector<Eigen::Index>& idx,
                    ClosedFormResult* start) {
  const int k = data.num_channels();
  const int p = 3 + 3 * k;
  const Eigen::Index ns = static_cast<Eigen::Index>(idx.size());
  SensorModel& m = start->model;
  const Eigen::Matrix3d a = m.Correction();
  Eigen::MatrixXd jac(ns, p);
  Eigen::VectorXd r(ns);
  double cost = std::numeric_limits<double>::infinity();
  for (int iter = 0; iter < 6; ++iter) {
    for (Eigen::Index row = 0; row < ns; ++row) {
      const Eigen::Index i = idx[static_cast<std::size_t>(row)];
      const Eigen::VectorXd u = data.aux.col(i);
      const Eigen::Vector3d v = a * (data.raw_nT.col(i) - m.bias_nT - m.s_nT_per_unit * u);
      const double norm = v.norm();
      const double ref = data.has_reference() ? data.ref_nT[i] : start->reference_nT;
      const Eigen::Vector3d w = a.transpose() * (v / norm);
      r[row] = norm - ref;
      jac.block<1, 3>(row, 0) = -w.transpose();
      for (int c = 0; c < k; ++c) jac.block<1, 3>(row, 3 + 3 * c) = -u[c] * w.transpose();
    }
    const double new_cost = r.squaredNorm();
    if (!(new_cost < cost) || !std::isfinite(new_cost)) break;
    cost = new_cost;
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(p, p);
    h.selfadjointView<Eigen::Lower>().rankUpdate(jac.transpose());
    h.diagonal() *= 1.0 + 1e-9;
    const Eigen::VectorXd g = jac.transpose() * r;
    const Eigen::VectorXd delta = h.selfadjointView<Eigen::Lower>().ldlt().solve(-g);
    if (!delta.allFinite()) break;
    SensorModel trial = m;
    trial.bias_nT += delta.head<3>();
    for (int c = 0; c < k; ++c) trial.s_nT_per_unit.col(c) += delta.segment<3>(3 + 3 * c);
    m = trial;
    if (delta.norm() < 1e-9 * (1.0 + m.bias_nT.norm())) break;
  }
}

}  // namespace

ClosedFormResult ClosedFormSolve(const DatasetView& data, const std::vector<Eigen::Index>& idx,
                                 const LinearSetup& ls) {
  if (ls.with_s && data.num_channels() > kClosedFormMaxQuadraticChannels) {
    LinearSetup shape = ls;
    shape.with_s = false;
    ClosedFormResult out = ClosedFormSolve(data, idx, shape);
    if (out.ok) RefineBiasAndS(data, idx, &out);
    if (out.ok && !out.model.Pack().allFinite()) {
      out.ok = false;
      out.message = "the two-stage start (many channels) is not finite";
    }
    return out;
  }
  ClosedFormResult out;
  const int k = data.num_channels();
  out.model = SensorModel::Identity(k);
  if (!ls.unknown_ref && !data.has_reference()) {
    out.message = "no reference magnitude given";
    return out;
  }
  const Eigen::Index ns = static_cast<Eigen::Index>(idx.size());
  out.samples_used = ns;
  if (ns == 0) {
    out.message = "no samples";
    return out;
  }
  Normalisation nm;
  if (!Normalise(data, idx, &nm, &out.message)) return out;
  // Columns: M terms, Mb (3), MS (3K), SᵀMb (K), SᵀMS (K(K+1)/2); the intercept bᵀMb is implicit.
  const int n_m = ls.form == MatrixForm::kIdentity ? 0 : ls.form == MatrixForm::kDiagonal ? 3 : 6;
  const int m = n_m + 3 + (ls.with_s ? 4 * k + k * (k + 1) / 2 : 0);
  if (ns < m + 1) {
    out.message = "fewer samples than unknowns of the linear start";
    return out;
  }
  Design ds = BuildDesign(data, idx, nm, ls);
  Eigen::VectorXd theta;
  double intercept = 0.0;
  if (!SolveDesign(&ds, ls.identity(), &theta, &intercept, &out.message)) return out;
  ScaledShape sh;
  if (!UnpackTheta(theta, ls, k, &sh, &out.message)) return out;
  if (!FixDefinitenessAndScale(ds, ls, &sh, &out)) return out;
  if (!ToPhysical(sh, nm, ls, intercept, k, &out)) return out;
  out.ok = true;
  return out;
}

LinearSetup SetupForLevel(ModelLevel level, ReferenceMode reference, int k) {
  LinearSetup ls;
  ls.form = level == ModelLevel::kBias        ? MatrixForm::kIdentity
            : level == ModelLevel::kBiasScale ? MatrixForm::kDiagonal
                                              : MatrixForm::kFull;
  ls.with_s = level == ModelLevel::kFull && k > 0;
  ls.unknown_ref = reference == ReferenceMode::kUnknownConstant;
  return ls;
}

ClosedFormResult ClosedFormOnSelection(const DatasetView& data, ModelLevel level,
                                       ReferenceMode reference, Eigen::Index max_samples,
                                       const SampleSelection& selection) {
  const LinearSetup ls = SetupForLevel(level, reference, data.num_channels());
  if (!ls.unknown_ref && !data.has_reference()) {
    ClosedFormResult out;
    out.model = SensorModel::Identity(data.num_channels());
    out.message = "no reference magnitude given";
    return out;
  }
  return ClosedFormSolve(data, SubsampleIndices(data, level, max_samples, selection), ls);
}

}  // namespace estimation_detail

ClosedFormResult ClosedFormStart(const DatasetView& data, ModelLevel level, ReferenceMode reference,
                                 Eigen::Index max_samples) {
  return estimation_detail::ClosedFormOnSelection(data, level, reference,
                                                  std::max<Eigen::Index>(1, max_samples), {});
}

}  // namespace magcal
