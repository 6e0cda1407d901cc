// Attitude-aided vector calibration: the vector residual's Jacobian against central
// differences, Wahba's rotation on exact data, recovery of a simulated 1.5° misalignment with T,
// bias and S, and the refusal of quaternions read in the wrong convention.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "../../src/estimation/vector_residual.h"
#include "magcal/core/angles.h"
#include "magcal/core/attitude.h"
#include "magcal/core/error.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

constexpr double kDeg = kRadPerDeg;

const Diagnostic* Find(const FitResult& fit, const std::string& code) {
  for (const Diagnostic& d : fit.diagnostics) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

/// A RAX-like pass with a 1.5° misalignment of the magnetometer to the body axes.
sim::SimulatedPass MisalignedPass(double misalignment_deg = 1.5, std::uint64_t seed = 3) {
  sim::PassConfig config;
  config.seed = seed;
  config.misalignment_deg = Eigen::Vector3d(0.6, -0.5, 0.62).normalized() * misalignment_deg;
  return sim::SimulatePass(config);
}

/// The attitude of a pass as a file of `convention` would give it, read as `as_read`.
AttitudeReference AttitudeOf(const sim::SimulatedPass& pass, const AttitudeConvention& file,
                             const AttitudeConvention& as_read) {
  AttitudeReference att;
  att.b_ref_nT = pass.b_teme_nT;
  att.frame = "teme";
  att.convention = ToString(as_read);
  att.q_ref_from_body.resize(4, pass.q_teme_from_body.cols());
  for (Eigen::Index i = 0; i < pass.q_teme_from_body.cols(); ++i) {
    const Eigen::Vector4d& t = pass.q_teme_from_body.col(i);
    const Eigen::Vector4d cols = AttitudeColumns(Eigen::Quaterniond(t[0], t[1], t[2], t[3]), file);
    const Eigen::Quaterniond q = ReferenceFromBody(cols, as_read);
    att.q_ref_from_body.col(i) << q.w(), q.x(), q.y(), q.z();
  }
  return att;
}

AttitudeReference AttitudeOf(const sim::SimulatedPass& pass) {
  return AttitudeOf(pass, AttitudeConvention{}, AttitudeConvention{});
}

TEST(VectorResidual, JacobianMatchesCentralDifferences) {
  const int k = 2;
  const int np = NumParameters(k);
  Eigen::VectorXd ext = Eigen::VectorXd::Zero(np + 4);
  ext.head(6) << 1.03, 0.97, 1.01, 0.02, -0.015, 0.03;
  ext.segment<3>(param::kBiasX) << 1200, -800, 300;
  ext.segment<6>(param::kFirstS) << 900, -400, 200, 1500, 300, -700;
  ext.segment<3>(estimation_detail::RotationIndex(k)) << 0.02, -0.3, 0.45;
  const Eigen::Vector3d v(21000, -14000, 33000), raw(20500, -15800, 34100);
  const double u[2] = {0.37, 0.12};
  Eigen::MatrixXd jac;
  estimation_detail::VectorResidual(ext, k, v, raw, u, &jac);
  for (int j = 0; j < np + 4; ++j) {
    if (j == np) continue;  // the R slot
    const double h = 1e-6 * std::max(1.0, std::abs(ext[j]));
    Eigen::VectorXd ep = ext, em = ext;
    ep[j] += h;
    em[j] -= h;
    const Eigen::Vector3d num = (estimation_detail::VectorResidual(ep, k, v, raw, u, nullptr) -
                                 estimation_detail::VectorResidual(em, k, v, raw, u, nullptr)) /
                                (2 * h);
    const double scale = std::max(1.0, num.norm());
    EXPECT_LT((jac.col(j) - num).norm() / scale, 1e-6) << "parameter " << j;
  }
  EXPECT_EQ(jac.col(np).norm(), 0.0);
}

TEST(VectorResidual, WahbaRecoversAnExactRotation) {
  const Eigen::Matrix3d truth =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  const Eigen::Matrix3Xd v = Eigen::Matrix3Xd::Random(3, 50) * 30000.0;
  double rms = 1.0;
  const Eigen::Matrix3d r = estimation_detail::WahbaRotation(truth * v, v, &rms);
  EXPECT_LT((r - truth).norm(), 1e-12);
  EXPECT_LT(rms, 1e-8);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(VectorCalibration, RecoversMisalignmentAndModelWithinThreeSigma) {
  const sim::SimulatedPass pass = MisalignedPass();
  VectorFitOptions opt;
  opt.scalar.level = ModelLevel::kFull;
  const VectorFitResult v = CalibrateVector(pass.data, AttitudeOf(pass), opt);
  ASSERT_TRUE(v.fit.summary.IsUsable()) << v.fit.summary.message;
  ASSERT_TRUE(v.fit.alignment.estimated);
  // The angle of R_fit·R_trueᵀ: the misalignment error.
  const Eigen::Matrix3d err =
      v.fit.alignment.SensorFromBody() *
      estimation_detail::RotationFromVector(pass.misalignment_rad).transpose();
  const double err_deg = Eigen::AngleAxisd(err).angle() / kDeg;
  EXPECT_LT(err_deg, 0.05);
  for (int a = 0; a < 3; ++a) {
    const double sig = v.fit.alignment.rotation_sigma_rad[a];
    EXPECT_GT(sig, 0.0);
    EXPECT_LT(std::abs(v.fit.alignment.rotation_rad[a] - pass.misalignment_rad[a]), 3 * sig)
        << "theta " << a;
  }
  const Eigen::VectorXd truth = pass.truth.Pack(), fit = v.fit.model.Pack();
  for (int j = 0; j < truth.size(); ++j) {
    ASSERT_GT(v.fit.sigma[j], 0.0) << v.fit.parameter_names[j];
    EXPECT_LT(std::abs(fit[j] - truth[j]), 3 * v.fit.sigma[j]) << v.fit.parameter_names[j];
  }
  // At the noise floor: the per-axis vector residual of the raw readings.
  const Eigen::Matrix3Xd r =
      VectorResiduals(v.fit.model, v.fit.alignment.SensorFromBody(), pass.data, pass.b_body_nT);
  const double rms = std::sqrt(r.squaredNorm() / (3.0 * static_cast<double>(r.cols())));
  EXPECT_NEAR(rms / pass.noise_floor_nT, 1.0, 0.05);
  EXPECT_EQ(Find(v.fit, "attitude_mismatch"), nullptr);
  EXPECT_EQ(Find(v.fit, "attitude_noise"), nullptr);
}

TEST(VectorCalibration, RotationTheScalarFitCannotSeeIsRecoveredWithAttitude) {
  const sim::SimulatedPass aligned = MisalignedPass(0.0), misaligned = MisalignedPass(1.5);
  FitOptions scalar;
  scalar.level = ModelLevel::kFull;
  const FitResult a = Calibrate(aligned.data, scalar), m = Calibrate(misaligned.data, scalar);
  // Magnitudes do not see the rotation: the same residual with or without it.
  EXPECT_NEAR(m.rmse_after_nT / a.rmse_after_nT, 1.0, 0.02);
  VectorFitOptions opt;
  opt.scalar = scalar;
  const VectorFitResult v = CalibrateVector(misaligned.data, AttitudeOf(misaligned), opt);
  ASSERT_TRUE(v.fit.summary.IsUsable());
  const double field_nT = misaligned.b_body_nT.colwise().norm().mean();
  // The scalar calibration's vectors are 1.5° off the body axes: per axis about
  // sqrt(2/9)·α·|B| over all directions (0.47·α·|B|).
  EXPECT_GT(v.fit.alignment.vector_rmse_start_nT, 0.4 * 1.5 * kDeg * field_nT);
  // With the attitude, the body-frame vectors are at the noise floor.
  EXPECT_LT(v.fit.alignment.vector_rmse_nT, 1.3 * misaligned.noise_floor_nT);
  EXPECT_LT(v.fit.alignment.vector_rmse_nT, 0.2 * v.fit.alignment.vector_rmse_start_nT);
  EXPECT_NEAR(v.fit.alignment.rotation_rad.norm() / kDeg, 1.5, 0.05);
}

TEST(VectorCalibration, WrongQuaternionConventionIsRefusedWithTheRightOneNamed) {
  const sim::SimulatedPass pass = MisalignedPass();
  using C = AttitudeConvention;
  C inverse;
  inverse.direction = C::Direction::kReferenceToBody;
  C scalar_last;
  scalar_last.order = C::Order::kScalarLast;
  VectorFitOptions opt;
  opt.scalar.level = ModelLevel::kFull;
  for (const C& file : {inverse, scalar_last}) {
    const VectorFitResult v = CalibrateVector(pass.data, AttitudeOf(pass, file, C{}), opt);
    EXPECT_EQ(v.fit.summary.status, FitStatus::kRefused) << ToString(file);
    const Diagnostic* d = Find(v.fit, "attitude_mismatch");
    ASSERT_NE(d, nullptr) << ToString(file);
    EXPECT_EQ(d->severity, DiagnosticSeverity::kError);
    EXPECT_GT(d->value, 100.0);  // far beyond the noise: not a subtle effect
    EXPECT_NE(d->message.find("'" + ToString(file) + "'"), std::string::npos) << d->message;
  }
}

TEST(VectorCalibration, JplQuaternionsReadAsJplGiveTheSameFit) {
  const sim::SimulatedPass pass = MisalignedPass();
  AttitudeConvention jpl;
  jpl.algebra = AttitudeConvention::Algebra::kJpl;
  VectorFitOptions opt;
  opt.scalar.level = ModelLevel::kConstant;
  const VectorFitResult a = CalibrateVector(pass.data, AttitudeOf(pass), opt);
  const VectorFitResult b = CalibrateVector(pass.data, AttitudeOf(pass, jpl, jpl), opt);
  EXPECT_LT((a.fit.alignment.rotation_rad - b.fit.alignment.rotation_rad).norm(), 1e-9);
}

TEST(VectorCalibration, RefusesOptionsItCannotFit) {
  const sim::SimulatedPass pass = MisalignedPass();
  VectorFitOptions opt;
  opt.scalar.loss = LossFunction::kHuber;
  EXPECT_THROW(CalibrateVector(pass.data, AttitudeOf(pass), opt), InputError);
  AttitudeReference att = AttitudeOf(pass);
  att.q_ref_from_body.col(5) *= 1.1;  // not a unit quaternion
  EXPECT_THROW(CalibrateVector(pass.data, att, {}), InputError);
}

TEST(AttitudeConvention, ParsesAndPrintsEveryPart) {
  const AttitudeConvention c = ParseAttitudeConvention("ref-to-body, scalar-last,JPL");
  EXPECT_EQ(ToString(c), "scalar-last,ref-to-body,jpl");
  EXPECT_EQ(ToString(ParseAttitudeConvention("")), "scalar-first,body-to-ref,hamilton");
  EXPECT_THROW(ParseAttitudeConvention("scalar-middle"), InputError);
  // PX4's vehicle_attitude.q: a 90° yaw (body x to NED east) rotates body x into east.
  const Eigen::Quaterniond q = ReferenceFromBody(
      Eigen::Vector4d(std::sqrt(0.5), 0, 0, std::sqrt(0.5)), AttitudeConvention{});
  EXPECT_LT((q * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
}

}  // namespace
}  // namespace magcal
