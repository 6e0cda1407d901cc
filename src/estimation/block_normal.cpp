// Block elimination of the binned normal equations: step and covariance.
#include "block_normal.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

namespace magcal::estimation_detail {
namespace {

/// Condition number of a symmetric positive semi-definite matrix after scaling to unit diagonal.
double ScaledCondition(const Eigen::MatrixXd& h) {
  if (h.rows() == 0) return 1.0;
  const Eigen::VectorXd d = h.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(d.asDiagonal() * h * d.asDiagonal(),
                                                     Eigen::EigenvaluesOnly);
  const Eigen::VectorXd ev = eig.eigenvalues();
  return ev[0] > 0 ? ev[ev.size() - 1] / ev[0] : std::numeric_limits<double>::infinity();
}

/// Inverse of a symmetric positive definite matrix through its diagonally scaled Cholesky
/// factor; false if it is not positive definite.
bool ScaledInverse(const Eigen::MatrixXd& h, Eigen::MatrixXd* inv) {
  const Eigen::Index n = h.rows();
  if (n == 0) {
    inv->resize(0, 0);
    return true;
  }
  const Eigen::VectorXd d = h.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  Eigen::LLT<Eigen::MatrixXd> llt(d.asDiagonal() * h * d.asDiagonal());
  if (llt.info() != Eigen::Success) return false;
  *inv = d.asDiagonal() * llt.solve(Eigen::MatrixXd::Identity(n, n)) * d.asDiagonal();
  return inv->allFinite();
}

}  // namespace

Eigen::MatrixXd BlockNormal::DenseMatrix() const {
  const int s = ps(), l = pl(), b = num_bins();
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(s + b * l, s + b * l);
  h.topLeftCorner(s, s) = hss;
  for (int j = 0; j < b; ++j) {
    const int o = s + j * l;
    h.block(o, o, l, l) = hll[static_cast<std::size_t>(j)];
    h.block(o, 0, l, s) = hls[static_cast<std::size_t>(j)];
    h.block(0, o, s, l) = hls[static_cast<std::size_t>(j)].transpose();
  }
  return h;
}

Eigen::VectorXd BlockNormal::DenseGradient() const {
  const int s = ps(), l = pl(), b = num_bins();
  Eigen::VectorXd g(s + b * l);
  g.head(s) = gs;
  for (int j = 0; j < b; ++j) g.segment(s + j * l, l) = gl[static_cast<std::size_t>(j)];
  return g;
}

bool SolveBlockNormal(const BlockNormal& ne, double mu, Eigen::VectorXd* ds,
                      std::vector<Eigen::VectorXd>* dl) {
  const int s = ne.ps(), b = ne.num_bins();
  Eigen::MatrixXd schur = ne.hss;
  schur.diagonal() += mu * ne.hss.diagonal().cwiseMax(1e-300);
  Eigen::VectorXd rhs = -ne.gs;
  std::vector<Eigen::LLT<Eigen::MatrixXd>> factors(static_cast<std::size_t>(b));
  for (int j = 0; j < b; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    Eigen::MatrixXd damped = ne.hll[jj];
    damped.diagonal() += mu * ne.hll[jj].diagonal().cwiseMax(1e-300);
    factors[jj].compute(damped);
    if (factors[jj].info() != Eigen::Success) return false;
    if (s == 0) continue;
    const Eigen::MatrixXd y = factors[jj].solve(ne.hls[jj]);  // H_ll⁻¹·H_ls
    schur.noalias() -= ne.hls[jj].transpose() * y;
    rhs.noalias() += y.transpose() * ne.gl[jj];
  }
  *ds = Eigen::VectorXd::Zero(s);
  if (s > 0) {
    Eigen::LLT<Eigen::MatrixXd> llt(schur);
    if (llt.info() != Eigen::Success) return false;
    *ds = llt.solve(rhs);
  }
  dl->assign(static_cast<std::size_t>(b), Eigen::VectorXd());
  for (int j = 0; j < b; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    Eigen::VectorXd r = -ne.gl[jj];
    if (s > 0) r.noalias() -= ne.hls[jj] * *ds;
    (*dl)[jj] = factors[jj].solve(r);
  }
  if (!ds->allFinite()) return false;
  for (const Eigen::VectorXd& v : *dl) {
    if (!v.allFinite()) return false;
  }
  return true;
}

BlockCovariance InvertBlockNormal(const BlockNormal& ne, double sigma2) {
  const int b = ne.num_bins();
  BlockCovariance out;
  out.ll.resize(static_cast<std::size_t>(b));
  out.ls.resize(static_cast<std::size_t>(b));
  std::vector<Eigen::MatrixXd> y(static_cast<std::size_t>(b));  // H_ll⁻¹·H_ls
  Eigen::MatrixXd schur = ne.hss;
  out.condition = 1.0;
  for (int j = 0; j < b; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    out.condition = std::max(out.condition, ScaledCondition(ne.hll[jj]));
    if (!ScaledInverse(ne.hll[jj], &out.ll[jj])) {
      out.condition = std::numeric_limits<double>::infinity();
      return out;
    }
    y[jj] = out.ll[jj] * ne.hls[jj];
    schur.noalias() -= ne.hls[jj].transpose() * y[jj];
  }
  schur = 0.5 * (schur + schur.transpose());
  out.condition = std::max(out.condition, ScaledCondition(schur));
  if (!ScaledInverse(schur, &out.ss)) {
    out.condition = std::numeric_limits<double>::infinity();
    return out;
  }
  for (int j = 0; j < b; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    out.ls[jj] = -y[jj] * out.ss;
    out.ll[jj] -= out.ls[jj] * y[jj].transpose();
    out.ll[jj] *= sigma2;
    out.ls[jj] *= sigma2;
  }
  out.ss *= sigma2;
  out.ok = true;
  return out;
}

}  // namespace magcal::estimation_detail
