// The vector residual, its analytic Jacobian and normal equations; rotation helpers.
#include "vector_residual.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

namespace magcal::estimation_detail {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& theta_rad) {
  const double angle = theta_rad.norm();
  if (angle < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, theta_rad / angle).toRotationMatrix();
}

Eigen::Vector3d VectorFromRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& theta_rad) {
  const double a = theta_rad.norm();
  const Eigen::Matrix3d s = Skew(theta_rad);
  double c1, c2;  // (1 − cos a)/a², (a − sin a)/a³, with their series below 1e-4 rad
  if (a < 1e-4) {
    c1 = 0.5 - a * a / 24.0;
    c2 = 1.0 / 6.0 - a * a / 120.0;
  } else {
    c1 = (1.0 - std::cos(a)) / (a * a);
    c2 = (a - std::sin(a)) / (a * a * a);
  }
  return Eigen::Matrix3d::Identity() + c1 * s + c2 * s * s;
}

Eigen::Vector3d VectorResidual(const Eigen::VectorXd& ext, int k, const Eigen::Vector3d& v_body,
                               const Eigen::Vector3d& raw, const double* u, Eigen::MatrixXd* jac) {
  const int np = NumParameters(k);
  const int ir = RotationIndex(k);
  const double a = ext[0], b = ext[1], c = ext[2], rho = ext[3], phi = ext[4], lam = ext[5];
  const Eigen::Vector3d theta = ext.segment<3>(ir);
  const Eigen::Matrix3d rot = RotationFromVector(theta);
  const Eigen::Matrix3d t = ScaleSkewMatrix(a, b, c, rho, phi, lam);
  const Eigen::Vector3d w = rot * v_body;
  Eigen::Vector3d r = t * w + ext.segment<3>(param::kBiasX) - raw;
  for (int ch = 0; ch < k; ++ch) r += u[ch] * ext.segment<3>(param::S(ch, 0));
  if (jac == nullptr) return r;
  jac->setZero(3, np + 4);
  const double sr = std::sin(rho), cr = std::cos(rho), sp = std::sin(phi), cp = std::cos(phi);
  const double sl = std::sin(lam), cl = std::cos(lam);
  Eigen::MatrixXd& j = *jac;
  j(0, param::kA) = w[0];
  j(1, param::kB) = sr * w[0] + cr * w[1];
  j(1, param::kRho) = b * (cr * w[0] - sr * w[1]);
  j(2, param::kC) = sl * w[0] + sp * cl * w[1] + cp * cl * w[2];
  j(2, param::kPhi) = c * (cp * cl * w[1] - sp * cl * w[2]);
  j(2, param::kLambda) = c * (cl * w[0] - sp * sl * w[1] - cp * sl * w[2]);
  j.block<3, 3>(0, param::kBiasX).setIdentity();
  for (int ch = 0; ch < k; ++ch) {
    j.block<3, 3>(0, param::S(ch, 0)) = u[ch] * Eigen::Matrix3d::Identity();
  }
  // R(θ + δ)·v ≈ R·v − [R·v]×·J_l(θ)·δ.
  j.block<3, 3>(0, ir) = -t * Skew(w) * LeftJacobian(theta);
  return r;
}

PartialSums VectorNormalEquations(const Eigen::VectorXd& ext, const std::vector<int>& free,
                                  const Dataset& data,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& b_body_nT) {
  const int k = data.num_channels();
  const int p = static_cast<int>(free.size());
  PartialSums ps;
  ps.pass = SumPass::kNormal;
  ps.num_channels = k;
  ps.jtj = Eigen::MatrixXd::Zero(p, p);
  ps.jtr = Eigen::VectorXd::Zero(p);
  Eigen::MatrixXd jac, jf(3, p);
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    const double* u = k > 0 ? data.aux.col(i).data() : nullptr;
    const Eigen::Vector3d r = VectorResidual(ext, k, b_body_nT.col(i), data.raw_nT.col(i), u, &jac);
    if (!r.allFinite()) {
      ps.finite = false;
      continue;
    }
    for (int q = 0; q < p; ++q) jf.col(q) = jac.col(free[static_cast<std::size_t>(q)]);
    ps.jtj.selfadjointView<Eigen::Lower>().rankUpdate(jf.transpose());
    ps.jtr.noalias() += jf.transpose() * r;
    ps.cost += 0.5 * r.squaredNorm();
    ps.sum_weighted_r2 += r.squaredNorm();
    ps.sum_weight += 3.0;
    ++ps.count;
  }
  ps.jtj = ps.jtj.selfadjointView<Eigen::Lower>();
  return ps;
}

Eigen::Matrix3d WahbaRotation(const Eigen::Ref<const Eigen::Matrix3Xd>& c_nT,
                              const Eigen::Ref<const Eigen::Matrix3Xd>& v_nT, double* rms_nT) {
  const Eigen::Matrix3d b = c_nT * v_nT.transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU(), v = svd.matrixV();
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (u * v.transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d rot = u * d * v.transpose();
  if (rms_nT != nullptr) {
    const double n = static_cast<double>(std::max<Eigen::Index>(1, c_nT.cols()));
    *rms_nT = std::sqrt((c_nT - rot * v_nT).squaredNorm() / (3.0 * n));
  }
  return rot;
}

}  // namespace magcal::estimation_detail
