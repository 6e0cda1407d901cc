// The analytic Jacobian of the magnitude residual against central finite differences, and the
// packed-vector round trip the estimator relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/magnitude_residual.h"
#include "magcal/estimation/model_selection.h"

namespace magcal {
namespace {

SensorModel SomeModel() {
  SensorModel m;
  m.a = 1.08;
  m.b = 0.91;
  m.c = 1.13;
  m.rho = 0.12;
  m.phi = -0.21;
  m.lambda = 0.17;
  m.bias_nT = Eigen::Vector3d(5200.0, -3300.0, 800.0);
  m.s_nT_per_unit.resize(3, 2);
  m.s_nT_per_unit << 2100.0, -900.0, -1700.0, 400.0, 1300.0, 2600.0;
  return m;
}

TEST(MagnitudeResidual, JacobianMatchesCentralDifferences) {
  const SensorModel model = SomeModel();
  const Eigen::VectorXd p = model.Pack();
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 30000.0);
  std::uniform_real_distribution<double> cur(0.0, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d y(g(rng), g(rng), g(rng));
    const Eigen::Vector2d u(cur(rng), cur(rng));
    const double ref = 35000.0;
    Eigen::VectorXd jac(p.size());
    const MagnitudeResidual res(model);
    const double r0 = res.Evaluate(y.data(), u.data(), ref, jac.data());
    // The residual itself is |A(y − c)| − R computed the slow way.
    EXPECT_NEAR(r0, model.Correct(y, u).norm() - ref, 1e-8);
    for (int j = 0; j < p.size(); ++j) {
      const double h = j < 6 ? 1e-6 : 1e-3;  // dimensionless / rad vs nT (or nT per A)
      Eigen::VectorXd pp = p, pm = p;
      pp[j] += h;
      pm[j] -= h;
      const double rp =
          MagnitudeResidual(SensorModel::Unpack(pp)).Evaluate(y.data(), u.data(), ref, nullptr);
      const double rm =
          MagnitudeResidual(SensorModel::Unpack(pm)).Evaluate(y.data(), u.data(), ref, nullptr);
      const double fd = (rp - rm) / (2 * h);
      EXPECT_NEAR(jac[j], fd, 1e-6 * std::max(1.0, std::abs(fd)))
          << "parameter " << j << " trial " << trial;
    }
  }
}

TEST(MagnitudeResidual, ResidualsFunctionMatchesCorrect) {
  const SensorModel model = SomeModel();
  Dataset d;
  d.raw_nT = Eigen::Matrix3Xd::Random(3, 50) * 40000.0;
  d.aux = Eigen::MatrixXd::Random(2, 50).cwiseAbs();
  d.aux_names = {"i1", "i2"};
  d.ref_nT = Eigen::VectorXd::Constant(50, 30000.0);
  const Eigen::VectorXd r = MagnitudeResiduals(model, d);
  for (Eigen::Index i = 0; i < 50; ++i) {
    EXPECT_NEAR(r[i], model.Correct(d.raw_nT.col(i), d.aux.col(i)).norm() - 30000.0, 1e-7);
  }
}

TEST(MagnitudeResidual, PackUnpackRoundTripOfEstimatedVector) {
  const SensorModel m = SomeModel();
  const Eigen::VectorXd p = m.Pack();
  ASSERT_EQ(p.size(), NumParameters(2));
  const SensorModel back = SensorModel::Unpack(p);
  EXPECT_EQ(back.Pack(), p);
  EXPECT_DOUBLE_EQ(p[param::kRho], m.rho);
  EXPECT_DOUBLE_EQ(p[param::S(1, 2)], m.s_nT_per_unit(2, 1));
  EXPECT_TRUE(back.ScaleSkew().isApprox(m.ScaleSkew(), 1e-15));
}

TEST(Names, RoundTripAndRejectUnknown) {
  for (ModelLevel l :
       {ModelLevel::kBias, ModelLevel::kBiasScale, ModelLevel::kConstant, ModelLevel::kFull}) {
    EXPECT_EQ(ParseModelLevel(ToString(l)), l);
  }
  for (LossFunction l : {LossFunction::kSquared, LossFunction::kHuber, LossFunction::kCauchy}) {
    EXPECT_EQ(ParseLossFunction(ToString(l)), l);
  }
  EXPECT_THROW(ParseModelLevel("ful"), InputError);
  EXPECT_THROW(ParseLossFunction("l1"), InputError);
}

TEST(AngularAccuracy, SmallAngleOfTheSeedTable) {
  // 903 nT at 50 µT: atan is not used, the ratio in rad shown in degrees: 1.0348°.
  EXPECT_NEAR(AngularAccuracyDeg(903.0, 50000.0), 903.0 / 50000.0 * 180.0 / M_PI, 1e-12);
  EXPECT_NEAR(AngularAccuracyDeg(903.0, 20000.0), 2.587, 1e-3);
}

TEST(FitOptions, IsValidNamesTheProblem) {
  FitOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.num_threads = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("num_threads"), std::string::npos);
  o = FitOptions{};
  o.loss_scale_nT = -1;
  EXPECT_FALSE(o.IsValid(&why));
}

}  // namespace
}  // namespace magcal
