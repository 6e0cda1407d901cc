// Staged calibration: a prior calibration's values for what the fit holds, single fixed
// parameters, covariance for the fitted part only (against the simulator's truth).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../../src/estimation/fit_extended.h"
#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/sim/simulator.h"
#include "test_helpers.h"

namespace magcal {
namespace {

using testing_support::ExpectedFloor;

class StagedPass : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { pass_ = new sim::SimulatedPass(sim::SimulatePass({})); }
  static void TearDownTestSuite() { delete pass_; }
  static sim::SimulatedPass* pass_;
  /// The ground calibration: the truth's shape and bias, no channels.
  static SensorModel GroundPrior() {
    SensorModel prior = pass_->truth;
    prior.s_nT_per_unit = Eigen::Matrix3Xd(3, 0);
    return prior;
  }
};
sim::SimulatedPass* StagedPass::pass_ = nullptr;

TEST_F(StagedPass, OnlySIsFittedWithShapeAndBiasHeldAtThePrior) {
  const sim::SimulatedPass& pass = *pass_;
  FitOptions opt;
  opt.prior = GroundPrior();
  opt.hold = ParseParameterGroups("shape,bias");
  const FitResult fit = Calibrate(pass.data, opt);
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  EXPECT_FALSE(fit.HasErrors());
  const Eigen::VectorXd truth = pass.truth.Pack();
  const Eigen::VectorXd est = fit.model.Pack();
  for (int j = 0; j < est.size(); ++j) {
    const bool is_s = j >= param::kFirstS;
    EXPECT_EQ(fit.estimated[static_cast<std::size_t>(j)], is_s) << fit.parameter_names[j];
    if (is_s) {
      ASSERT_GT(fit.sigma[j], 0.0);
      EXPECT_LT(std::abs(est[j] - truth[j]), 3 * fit.sigma[j]) << fit.parameter_names[j];
    } else {
      EXPECT_EQ(est[j], truth[j]) << fit.parameter_names[j];  // held exactly at the prior
      EXPECT_EQ(fit.sigma[j], 0.0);
      EXPECT_EQ(fit.covariance.row(j).cwiseAbs().maxCoeff(), 0.0);
    }
  }
  EXPECT_NEAR(fit.rmse_after_nT / ExpectedFloor(pass), 1.0, 0.03);
  // Holding the truth leaves fewer free parameters: smaller σ of S than the full fit's.
  const FitResult full = Calibrate(pass.data);
  for (int j = param::kFirstS; j < est.size(); ++j) EXPECT_LT(fit.sigma[j], full.sigma[j]);
}

TEST_F(StagedPass, AWrongHeldValueShowsInTheResidual) {
  const sim::SimulatedPass& pass = *pass_;
  FitOptions opt;
  opt.prior = GroundPrior();
  opt.hold = ParseParameterGroups("shape,bias");
  opt.prior->bias_nT.x() += 400.0;  // the ground calibration is off by 400 nT on x
  const FitResult wrong = Calibrate(pass.data, opt);
  ASSERT_TRUE(wrong.summary.IsUsable());
  EXPECT_EQ(wrong.model.bias_nT.x(), pass.truth.bias_nT.x() + 400.0);
  EXPECT_GT(wrong.rmse_after_nT, 1.5 * ExpectedFloor(pass));
  // A single fixed parameter at a wrong value (bias_y 400 nT off, the rest fitted) shows too.
  FitOptions one;
  one.fixed.push_back(
      ParseFixedParameter("bias_y_nT=" + std::to_string(pass.truth.bias_nT.y() + 400)));
  const FitResult fixed_wrong = Calibrate(pass.data, one);
  EXPECT_FALSE(fixed_wrong.estimated[param::kBiasY]);
  EXPECT_GT(fixed_wrong.rmse_after_nT, 1.5 * ExpectedFloor(pass));
  // At its true value it does not.
  one.fixed[0].value = pass.truth.bias_nT.y();
  const FitResult fixed_right = Calibrate(pass.data, one);
  EXPECT_NEAR(fixed_right.rmse_after_nT / ExpectedFloor(pass), 1.0, 0.03);
  EXPECT_EQ(fixed_right.sigma[param::kBiasY], 0.0);
  const Eigen::VectorXd truth = pass.truth.Pack();
  for (int j = 0; j < truth.size(); ++j) {
    if (j == param::kBiasY) continue;
    EXPECT_LT(std::abs(fixed_right.model.Pack()[j] - truth[j]), 3 * fixed_right.sigma[j])
        << fixed_right.parameter_names[j];
  }
}

TEST_F(StagedPass, HeldChannelsUseThePriorsS) {
  const sim::SimulatedPass& pass = *pass_;
  FitOptions opt;
  opt.prior = pass.truth;
  opt.hold.channels = true;
  const FitResult fit = Calibrate(pass.data, opt);
  ASSERT_TRUE(fit.summary.IsUsable());
  EXPECT_TRUE(fit.model.s_nT_per_unit.isApprox(pass.truth.s_nT_per_unit));
  EXPECT_NEAR(fit.rmse_after_nT / ExpectedFloor(pass), 1.0, 0.03);
  const Eigen::VectorXd truth = pass.truth.Pack();
  for (int j = 0; j < param::kFirstS; ++j) {
    EXPECT_TRUE(fit.estimated[static_cast<std::size_t>(j)]);
    EXPECT_LT(std::abs(fit.model.Pack()[j] - truth[j]), 3 * fit.sigma[j]) << fit.parameter_names[j];
  }
}

TEST_F(StagedPass, EverythingHeldIsRefusedNotFitted) {
  // No free parameter is left: refused with the reason (this once crashed on an empty
  // covariance), at every level, whether held by group or by single parameters.
  FitOptions opt;
  opt.prior = pass_->truth;
  opt.hold = ParseParameterGroups("shape,bias,channels");
  try {
    Calibrate(pass_->data, opt);
    FAIL() << "fitted nothing";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nothing to fit"), std::string::npos) << e.what();
  }
  FitOptions bias;
  bias.level = ModelLevel::kBias;
  for (const char* name : {"bias_x_nT", "bias_y_nT", "bias_z_nT"}) {
    bias.fixed.push_back(ParseFixedParameter(name));
  }
  EXPECT_THROW(Calibrate(pass_->data, bias), InputError);
  bias.fixed.pop_back();  // one parameter free: fitted
  EXPECT_TRUE(Calibrate(pass_->data, bias).estimated[param::kBiasZ]);
}

TEST(StagedOptions, ParsingAndRefusals) {
  const ParameterGroups g = ParseParameterGroups("shape,bias");
  EXPECT_TRUE(g.scale && g.angles && g.bias && !g.channels);
  EXPECT_EQ(ToString(g), "scale,angles,bias");
  EXPECT_TRUE(ParseParameterGroups("s").channels);
  EXPECT_FALSE(ParseParameterGroups("").Any());
  EXPECT_THROW(ParseParameterGroups("shape,offsets"), InputError);
  const FixedParameter f = ParseFixedParameter("rho_rad=0.01");
  EXPECT_EQ(f.name, "rho_rad");
  ASSERT_TRUE(f.value.has_value());
  EXPECT_DOUBLE_EQ(*f.value, 0.01);
  EXPECT_FALSE(ParseFixedParameter("tau_s").value.has_value());
  EXPECT_THROW(ParseFixedParameter("rho_rad=abc"), InputError);
  EXPECT_THROW(ParseFixedParameter("=1"), InputError);

  sim::PassConfig cfg;
  cfg.duration_s = 600;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions opt;
  opt.fixed.push_back(ParseFixedParameter("bias_w_nT=1"));
  EXPECT_THROW(Calibrate(pass.data, opt), InputError);  // not a parameter
  opt.fixed.clear();
  SensorModel prior = SensorModel::Identity(2);
  opt.prior = prior;
  EXPECT_THROW(Calibrate(pass.data, opt), InputError);  // 2 channels against 4
  opt.prior->a = -1;
  std::string why;
  EXPECT_FALSE(opt.IsValid(&why));
  EXPECT_NE(why.find("prior"), std::string::npos);
}

TEST(StagedOptions, AlignPriorChannelsByName) {
  SensorModel prior = SensorModel::Identity(2);
  prior.s_nT_per_unit << 1, 2, 3, 4, 5, 6;
  std::vector<std::string> dropped;
  const SensorModel m = AlignPriorChannels(prior, {"i_a", "i_b"}, {"i_b", "i_c"}, &dropped);
  ASSERT_EQ(m.num_channels(), 2);
  EXPECT_TRUE(m.s_nT_per_unit.col(0).isApprox(prior.s_nT_per_unit.col(1)));
  EXPECT_EQ(m.s_nT_per_unit.col(1).norm(), 0.0);
  ASSERT_EQ(dropped.size(), 1u);
  EXPECT_EQ(dropped[0], "i_a");
}

}  // namespace
}  // namespace magcal

namespace magcal {
namespace {

// A prior with held groups runs through the partial-sum driver; the extended in-memory fit
// (its own Levenberg–Marquardt loop, used for the model terms) reaches the same minimum.
TEST_F(StagedPass, StagedFitThroughTheSumsEqualsTheExtendedInMemoryFit) {
  SensorModel prior = pass_->truth;
  prior.bias_nT += Eigen::Vector3d(40.0, -25.0, 10.0);
  FitOptions o;
  o.prior = prior;
  o.hold = ParseParameterGroups("shape,bias");
  const FitResult sums = Calibrate(pass_->data, o);
  const FitResult extended = estimation_detail::FitExtended(pass_->data, o, {});
  ASSERT_TRUE(sums.summary.IsUsable());
  ASSERT_TRUE(extended.summary.IsUsable());
  const Eigen::VectorXd a = sums.model.Pack(), b = extended.model.Pack();
  for (Eigen::Index j = 0; j < a.size(); ++j) {
    EXPECT_NEAR(a[j], b[j], 1e-6 * std::max(1.0, std::abs(b[j])))
        << sums.parameter_names[static_cast<std::size_t>(j)];
    EXPECT_NEAR(sums.sigma[j], extended.sigma[j], 1e-4 * extended.sigma[j] + 1e-300);
  }
  EXPECT_EQ(sums.estimated, extended.estimated);
  EXPECT_NEAR(sums.rmse_after_nT, extended.rmse_after_nT, 1e-6 * extended.rmse_after_nT);
  EXPECT_NEAR(sums.bic, extended.bic, 1e-6 * std::abs(extended.bic));
}

}  // namespace
}  // namespace magcal
