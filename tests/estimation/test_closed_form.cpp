// The closed-form start is exact on noise-free data: it must recover the simulator's truth.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>

#include "magcal/estimation/closed_form.h"
#include "test_helpers.h"

namespace magcal {
namespace {

sim::PassConfig NoiseFree() {
  sim::PassConfig c;
  c.noise_nT = 0.0;
  c.quantization_nT = 0.0;
  c.panel_current_noise_A = 0.0;
  return c;
}

void ExpectSameModel(const SensorModel& est, const SensorModel& truth, double scale_tol,
                     double nt_tol) {
  EXPECT_NEAR(est.a, truth.a, scale_tol);
  EXPECT_NEAR(est.b, truth.b, scale_tol);
  EXPECT_NEAR(est.c, truth.c, scale_tol);
  EXPECT_NEAR(est.rho, truth.rho, scale_tol);
  EXPECT_NEAR(est.phi, truth.phi, scale_tol);
  EXPECT_NEAR(est.lambda, truth.lambda, scale_tol);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(est.bias_nT[a], truth.bias_nT[a], nt_tol);
  ASSERT_EQ(est.num_channels(), truth.num_channels());
  for (int k = 0; k < truth.num_channels(); ++k) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(est.s_nT_per_unit(a, k), truth.s_nT_per_unit(a, k), nt_tol);
    }
  }
}

TEST(ClosedForm, ReverseCholeskyGivesLowerTriangularFactor) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int t = 0; t < 50; ++t) {
    Eigen::Matrix3d x;
    for (int i = 0; i < 9; ++i) x(i / 3, i % 3) = g(rng);
    const Eigen::Matrix3d m = x * x.transpose() + 0.1 * Eigen::Matrix3d::Identity();
    Eigen::Matrix3d a;
    ASSERT_TRUE(ReverseCholesky(m, &a));
    EXPECT_EQ(a(0, 1), 0.0);
    EXPECT_EQ(a(0, 2), 0.0);
    EXPECT_EQ(a(1, 2), 0.0);
    EXPECT_GT(a.diagonal().minCoeff(), 0.0);
    EXPECT_TRUE((a.transpose() * a).isApprox(m, 1e-12));
  }
  Eigen::Matrix3d a;
  EXPECT_FALSE(ReverseCholesky(Eigen::Vector3d(1.0, -1.0, 2.0).asDiagonal().toDenseMatrix(), &a));
}

TEST(ClosedForm, ExactOnNoiseFreeDataWithTimeVaryingReference) {
  const sim::SimulatedPass pass = sim::SimulatePass(NoiseFree());
  const ClosedFormResult cf = ClosedFormStart(pass.data, ModelLevel::kFull, ReferenceMode::kGiven);
  ASSERT_TRUE(cf.ok) << cf.message;
  EXPECT_TRUE(cf.positive_definite);
  ExpectSameModel(cf.model, pass.truth, 1e-7, 1e-3);
}

TEST(ClosedForm, ExactOnNoiseFreeDataWithConstantReference) {
  // A constant R: the linear system must still fix the scale (a free bᵀMb would absorb R²).
  sim::PassConfig cfg = NoiseFree();
  const sim::SimulatedPass pass = sim::SimulatePass(cfg, testing_support::GroundField);
  ASSERT_LT(pass.data.ref_nT.maxCoeff() - pass.data.ref_nT.minCoeff(), 1e-6);
  const ClosedFormResult cf = ClosedFormStart(pass.data, ModelLevel::kFull, ReferenceMode::kGiven);
  ASSERT_TRUE(cf.ok) << cf.message;
  ExpectSameModel(cf.model, pass.truth, 1e-7, 1e-3);
}

TEST(ClosedForm, UnknownConstantReferenceRecoversShapeWithAEqualOne) {
  sim::PassConfig cfg = NoiseFree();
  cfg.truth.s_nT_per_unit.setZero();
  const sim::SimulatedPass pass = sim::SimulatePass(cfg, testing_support::GroundField);
  Dataset ground;
  ground.raw_nT = pass.data.raw_nT;
  const ClosedFormResult cf =
      ClosedFormStart(ground, ModelLevel::kConstant, ReferenceMode::kUnknownConstant);
  ASSERT_TRUE(cf.ok) << cf.message;
  // Convention: a = 1, so T_est = T_true / a_true and R_est = a_true·|B|.
  SensorModel expect = pass.truth;
  expect.a = 1.0;
  expect.b = pass.truth.b / pass.truth.a;
  expect.c = pass.truth.c / pass.truth.a;
  expect.s_nT_per_unit.resize(3, 0);
  ExpectSameModel(cf.model, expect, 1e-7, 1e-3);
  EXPECT_NEAR(cf.reference_nT, pass.truth.a * 48500.0, 1e-3);
}

TEST(ClosedForm, BiasOnlyAndBiasScaleLevelsAreExactForTheirModels) {
  sim::PassConfig cfg = NoiseFree();
  cfg.truth = SensorModel::Identity(4);
  cfg.truth.bias_nT = Eigen::Vector3d(12000.0, -7000.0, 3000.0);
  const sim::SimulatedPass p1 = sim::SimulatePass(cfg);
  const ClosedFormResult b = ClosedFormStart(p1.data, ModelLevel::kBias, ReferenceMode::kGiven);
  ASSERT_TRUE(b.ok) << b.message;
  ExpectSameModel(b.model, cfg.truth, 1e-12, 1e-4);
  Dataset ground;
  ground.raw_nT = sim::SimulatePass(cfg, testing_support::GroundField).data.raw_nT;
  const ClosedFormResult bu =
      ClosedFormStart(ground, ModelLevel::kBias, ReferenceMode::kUnknownConstant);
  ASSERT_TRUE(bu.ok) << bu.message;
  EXPECT_NEAR(bu.reference_nT, 48500.0, 1e-4);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(bu.model.bias_nT[a], cfg.truth.bias_nT[a], 1e-4);

  cfg.truth.a = 1.2;
  cfg.truth.b = 0.85;
  cfg.truth.c = 1.05;
  const sim::SimulatedPass p2 = sim::SimulatePass(cfg);
  const ClosedFormResult bs =
      ClosedFormStart(p2.data, ModelLevel::kBiasScale, ReferenceMode::kGiven);
  ASSERT_TRUE(bs.ok) << bs.message;
  ExpectSameModel(bs.model, cfg.truth, 1e-9, 1e-4);
}

TEST(ClosedForm, SubsampleIsDeterministicAndBounded) {
  const sim::SimulatedPass pass = sim::SimulatePass(sim::PassConfig{});
  const ClosedFormResult a =
      ClosedFormStart(pass.data, ModelLevel::kFull, ReferenceMode::kGiven, 2000);
  const ClosedFormResult b =
      ClosedFormStart(pass.data, ModelLevel::kFull, ReferenceMode::kGiven, 2000);
  ASSERT_TRUE(a.ok);
  EXPECT_LE(a.samples_used, 2000);
  EXPECT_GE(a.samples_used, 1500);
  EXPECT_EQ(a.model.Pack(), b.model.Pack());
}

}  // namespace
}  // namespace magcal
