#include "magcal/core/sensor_model.h"

#include <Eigen/LU>
#include <Eigen/QR>

#include "magcal/core/error.h"

namespace magcal {

SensorModel SensorModel::Identity(int num_channels) {
  SensorModel m;
  m.s_nT_per_unit = Eigen::Matrix3Xd::Zero(3, num_channels);
  return m;
}

Eigen::Matrix3d SensorModel::Correction() const {
  // Inverse of a lower-triangular matrix by forward substitution: stays exactly triangular.
  const Eigen::Matrix3d t = ScaleSkew();
  return t.triangularView<Eigen::Lower>().solve(Eigen::Matrix3d::Identity());
}

Eigen::Vector3d SensorModel::Offset(const Eigen::Ref<const Eigen::VectorXd>& u) const {
  if (u.size() != num_channels()) {
    throw InputError("sensor model has " + std::to_string(num_channels()) +
                     " telemetry channels but " + std::to_string(u.size()) + " values were given");
  }
  Eigen::Vector3d offset = bias_nT;
  if (num_channels() > 0) offset.noalias() += s_nT_per_unit * u;
  return offset;
}

Eigen::Vector3d SensorModel::Distort(const Eigen::Vector3d& b_sensor_nT,
                                     const Eigen::Ref<const Eigen::VectorXd>& u) const {
  return ScaleSkew() * b_sensor_nT + Offset(u);
}

Eigen::Vector3d SensorModel::Correct(const Eigen::Vector3d& raw_nT,
                                     const Eigen::Ref<const Eigen::VectorXd>& u) const {
  return ScaleSkew().triangularView<Eigen::Lower>().solve(raw_nT - Offset(u));
}

Eigen::VectorXd SensorModel::Pack() const {
  const int k = num_channels();
  Eigen::VectorXd p(NumParameters(k));
  p[param::kA] = a;
  p[param::kB] = b;
  p[param::kC] = c;
  p[param::kRho] = rho;
  p[param::kPhi] = phi;
  p[param::kLambda] = lambda;
  p.segment<3>(param::kBiasX) = bias_nT;
  for (int ch = 0; ch < k; ++ch) p.segment<3>(param::S(ch, 0)) = s_nT_per_unit.col(ch);
  return p;
}

SensorModel SensorModel::Unpack(const Eigen::Ref<const Eigen::VectorXd>& p) {
  if (p.size() < 9 || (p.size() - 9) % 3 != 0) {
    throw InputError("a packed parameter vector has 9 + 3K entries; got " +
                     std::to_string(p.size()));
  }
  const int k = static_cast<int>((p.size() - 9) / 3);
  SensorModel m;
  m.a = p[param::kA];
  m.b = p[param::kB];
  m.c = p[param::kC];
  m.rho = p[param::kRho];
  m.phi = p[param::kPhi];
  m.lambda = p[param::kLambda];
  m.bias_nT = p.segment<3>(param::kBiasX);
  m.s_nT_per_unit.resize(3, k);
  for (int ch = 0; ch < k; ++ch) m.s_nT_per_unit.col(ch) = p.segment<3>(param::S(ch, 0));
  return m;
}

MatrixOffsetForm SensorModel::ToMatrixOffset() const {
  MatrixOffsetForm f;
  f.a_matrix = Correction();
  f.offset_nT = bias_nT;
  f.s_nT_per_unit = s_nT_per_unit;
  return f;
}

SensorModel SensorModel::FromScaleSkew(const Eigen::Matrix3d& t, const Eigen::Vector3d& bias_nT,
                                       const Eigen::Matrix3Xd& s_nT_per_unit) {
  if (!t.allFinite() || !bias_nT.allFinite() || !s_nT_per_unit.allFinite()) {
    throw InputError("scale/skew matrix, bias or S has non-finite entries");
  }
  const double upper = std::abs(t(0, 1)) + std::abs(t(0, 2)) + std::abs(t(1, 2));
  if (upper > 1e-12 * t.norm()) {
    throw InputError("scale/skew matrix T must be lower-triangular");
  }
  if (!(t(0, 0) > 0 && t(1, 1) > 0 && t(2, 2) > 0)) {
    throw InputError("scale/skew matrix T must have a positive diagonal (no reflected axes)");
  }
  SensorModel m;
  m.a = t(0, 0);
  m.b = std::hypot(t(1, 0), t(1, 1));
  m.rho = std::atan2(t(1, 0), t(1, 1));
  m.c = t.row(2).norm();
  m.lambda = std::asin(t(2, 0) / m.c);
  m.phi = std::atan2(t(2, 1), t(2, 2));
  m.bias_nT = bias_nT;
  m.s_nT_per_unit = s_nT_per_unit;
  return m;
}

SensorModel SensorModel::FromMatrixOffset(const MatrixOffsetForm& form) {
  if (!form.a_matrix.allFinite()) throw InputError("correction matrix A has non-finite entries");
  Eigen::FullPivLU<Eigen::Matrix3d> lu(form.a_matrix);
  if (!lu.isInvertible()) throw InputError("correction matrix A is singular");
  const Eigen::Matrix3d t = lu.inverse();
  // T = L·Q: take the QR factorisation of Tᵀ = Q₁·R, so T = Rᵀ·Q₁ᵀ with Rᵀ lower-triangular;
  // then flip signs so that L has a positive diagonal (D·D = I absorbed into Q).
  Eigen::HouseholderQR<Eigen::Matrix3d> qr(t.transpose());
  Eigen::Matrix3d l = qr.matrixQR().triangularView<Eigen::Upper>().toDenseMatrix().transpose();
  for (int i = 0; i < 3; ++i) {
    if (l(i, i) < 0) l.col(i) = -l.col(i);
  }
  if (t.determinant() < 0) {
    throw InputError("correction matrix A has a negative determinant: it reflects an axis");
  }
  return FromScaleSkew(l, form.offset_nT, form.s_nT_per_unit);
}

// Usable numbers: scale factors within 1e-6..1e6, |bias| and |S| entries at most 1e12 nT (per
// unit), a finite correction matrix with entries at most 1e12. Beyond these the correction (or
// what it is applied to) overflows to infinity or NaN.
namespace {
constexpr double kMinScale = 1e-6;      // smallest scale factor a, b, c
constexpr double kMaxScale = 1e6;       // largest scale factor a, b, c
constexpr double kMaxOffset_nT = 1e12;  // largest |bias| (nT), |S| (nT per unit)
}  // namespace

bool SensorModel::IsValid(std::string* why) const {
  auto fail = [why](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  const Eigen::VectorXd p = Pack();
  if (!p.allFinite()) return fail("a parameter is not finite");
  if (!(a > 0 && b > 0 && c > 0)) return fail("scale factors a, b, c must be positive");
  constexpr double kHalfPi = 1.5707963267948966;
  if (std::abs(rho) >= kHalfPi || std::abs(phi) >= kHalfPi || std::abs(lambda) >= kHalfPi) {
    return fail("non-orthogonality angles must lie within (-90°, 90°)");
  }
  // Extreme but finite values overflow the correction (or everything it is applied to).
  if (!(a >= kMinScale && a <= kMaxScale && b >= kMinScale && b <= kMaxScale && c >= kMinScale &&
        c <= kMaxScale)) {
    return fail("scale factors a, b, c must lie within 1e-6..1e6");
  }
  if (!(bias_nT.cwiseAbs().maxCoeff() <= kMaxOffset_nT) ||
      (num_channels() > 0 && !(s_nT_per_unit.cwiseAbs().maxCoeff() <= kMaxOffset_nT))) {
    return fail("bias and S entries must lie within +-1e12 nT (per unit)");
  }
  const Eigen::Matrix3d correction = Correction();
  if (!correction.allFinite() || !(correction.cwiseAbs().maxCoeff() <= 1e12)) {
    return fail("the correction matrix overflows (angles too close to 90°?)");
  }
  return true;
}

std::vector<std::string> SensorModel::ParameterNames(
    const std::vector<std::string>& channel_names) {
  std::vector<std::string> names = {"a",         "b",         "c",         "rho_rad", "phi_rad",
                                    "lambda_rad", "bias_x_nT", "bias_y_nT", "bias_z_nT"};
  for (const auto& ch : channel_names) {
    for (const char* axis : {"x", "y", "z"}) names.push_back(std::string("s_") + axis + "_" + ch);
  }
  return names;
}

}  // namespace magcal
