#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "magcal/core/error.h"
#include "magcal/core/sensor_model.h"

namespace magcal {
namespace {

SensorModel Example() {
  SensorModel m;
  m.a = 1.05;
  m.b = 0.93;
  m.c = 1.11;
  m.rho = 0.04;
  m.phi = -0.03;
  m.lambda = 0.05;
  m.bias_nT = Eigen::Vector3d(1200, -800, 4500);
  m.s_nT_per_unit.resize(3, 2);
  m.s_nT_per_unit << 1000, -2000, 300, 400, -1500, 2500;
  return m;
}

TEST(SensorModel, CorrectInvertsDistort) {
  const SensorModel m = Example();
  const Eigen::Vector3d b(21000, -13000, 40000);
  const Eigen::Vector2d u(0.3, 0.1);
  const Eigen::Vector3d raw = m.Distort(b, u);
  EXPECT_LT((m.Correct(raw, u) - b).norm(), 1e-9);
}

TEST(SensorModel, CorrectionIsInverseOfScaleSkewAndLowerTriangular) {
  const SensorModel m = Example();
  const Eigen::Matrix3d a = m.Correction();
  EXPECT_LT((a * m.ScaleSkew() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_EQ(a(0, 1), 0.0);
  EXPECT_EQ(a(0, 2), 0.0);
  EXPECT_EQ(a(1, 2), 0.0);
}

TEST(SensorModel, ScaleSkewMatchesFosterElkaimForm) {
  // Row norms of T are the scale factors; the first row has no cross-axis term.
  const SensorModel m = Example();
  const Eigen::Matrix3d t = m.ScaleSkew();
  EXPECT_NEAR(t.row(0).norm(), m.a, 1e-15);
  EXPECT_NEAR(t.row(1).norm(), m.b, 1e-15);
  EXPECT_NEAR(t.row(2).norm(), m.c, 1e-15);
  EXPECT_NEAR(std::asin(t(1, 0) / m.b), m.rho, 1e-15);
  EXPECT_NEAR(std::asin(t(2, 0) / m.c), m.lambda, 1e-15);
}

TEST(SensorModel, PackUnpackRoundTrip) {
  const SensorModel m = Example();
  const Eigen::VectorXd p = m.Pack();
  ASSERT_EQ(p.size(), NumParameters(2));
  EXPECT_EQ(p[param::S(1, 2)], m.s_nT_per_unit(2, 1));
  const SensorModel back = SensorModel::Unpack(p);
  EXPECT_EQ(back.Pack(), p);
  EXPECT_THROW(SensorModel::Unpack(Eigen::VectorXd::Zero(10)), InputError);
}

TEST(SensorModel, FromMatrixOffsetDropsTheUnobservableRotation) {
  const SensorModel m = Example();
  // A distortion T·Q with a rotation Q gives the same magnitudes; the factorisation recovers T.
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  MatrixOffsetForm form = m.ToMatrixOffset();
  form.a_matrix = (m.ScaleSkew() * q).inverse();
  const SensorModel back = SensorModel::FromMatrixOffset(form);
  EXPECT_LT((back.Pack() - m.Pack()).norm(), 1e-9);
}

TEST(SensorModel, FromMatrixOffsetRefusesReflectionAndSingular) {
  MatrixOffsetForm form;
  form.a_matrix = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_THROW(SensorModel::FromMatrixOffset(form), InputError);
  form.a_matrix = Eigen::Vector3d(1, 1, 0).asDiagonal();
  EXPECT_THROW(SensorModel::FromMatrixOffset(form), InputError);
}

TEST(SensorModel, ValidityRejectsNegativeScaleAndNaN) {
  SensorModel m = Example();
  EXPECT_TRUE(m.IsValid());
  m.b = -1.0;
  std::string why;
  EXPECT_FALSE(m.IsValid(&why));
  EXPECT_NE(why.find("positive"), std::string::npos);
  m = Example();
  m.bias_nT.x() = std::nan("");
  EXPECT_FALSE(m.IsValid());
}

TEST(SensorModel, ParameterNames) {
  const auto names = SensorModel::ParameterNames({"i_px"});
  ASSERT_EQ(names.size(), 12u);
  EXPECT_EQ(names[9], "s_x_i_px");
  EXPECT_EQ(names[11], "s_z_i_px");
}

}  // namespace
}  // namespace magcal
