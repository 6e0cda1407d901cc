// The slow linear bias drift b(t) = b₀ + ḃ·(t − t₀)/86400 against simulation truth: 5 nT/day
// over 30 days recovered within 3σ, with the bias at t₀, the rest of the model, and the choice
// of t₀ a re-parametrisation only.

#include <gtest/gtest.h>

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

const Eigen::Vector3d kDrift(5.0, -5.0, 5.0);

/// 30 days at one sample per 50 s whose bias drifts 5 nT/day on each axis (signs differ).
const sim::SimulatedPass& DriftingMonth() {
  static const sim::SimulatedPass pass = [] {
    sim::PassConfig cfg;
    cfg.seed = 21;
    cfg.duration_s = 30 * 86400.0;
    cfg.rate_hz = 0.02;
    cfg.field_model = "dipole";
    cfg.bias_drift_nT_per_day = kDrift;
    return sim::SimulatePass(cfg);
  }();
  return pass;
}

TEST(BiasDrift, FiveNtPerDayOverThirtyDaysRecoveredWithin3Sigma) {
  const sim::SimulatedPass& pass = DriftingMonth();
  const Dataset& d = pass.data;
  FitOptions opt;
  opt.estimate_bias_drift = true;
  const FitResult fit = Calibrate(d, opt);
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  EXPECT_FALSE(fit.HasErrors());
  ASSERT_TRUE(fit.has_bias_drift);
  EXPECT_EQ(fit.level, ModelLevel::kFull);
  EXPECT_EQ(fit.channel_names, d.aux_names);  // the drift channel is not one of the model's
  ASSERT_EQ(fit.model.num_channels(), d.num_channels());
  ASSERT_EQ(fit.sigma.size(), fit.model.num_parameters());
  EXPECT_NEAR(fit.bias_drift_reference_time_s, d.time_s.mean(), 1e-6);
  for (int a = 0; a < 3; ++a) {
    const double s = fit.bias_drift_sigma_nT_per_day[a];
    ASSERT_GT(s, 0.0);
    EXPECT_LT(s, 0.5);  // 30 days pin 5 nT/day to better than 10 %
    EXPECT_LT(std::abs(fit.bias_drift_nT_per_day[a] - kDrift[a]), 3 * s)
        << a << ": " << fit.bias_drift_nT_per_day[a] << " +/- " << s;
  }
  // The bias is the one at t₀; the rest of the model is the truth's.
  Eigen::VectorXd truth = pass.truth.Pack();
  const double days = (fit.bias_drift_reference_time_s - d.time_s[0]) / 86400.0;
  truth.segment<3>(6) += kDrift * days;
  const Eigen::VectorXd p = fit.model.Pack();
  for (int j = 0; j < truth.size(); ++j) {
    EXPECT_LT(std::abs(p[j] - truth[j]), 3 * fit.sigma[j]) << fit.parameter_names[j];
  }
  // Without the term the fit is worse by the drift's 150 nT spread... and with it at the floor.
  const FitResult plain = Calibrate(d);
  EXPECT_GT(plain.rmse_after_nT, 1.1 * fit.rmse_after_nT);
  EXPECT_NEAR(fit.rmse_after_nT / pass.noise_floor_nT, 1.0, 0.05);
}

TEST(BiasDrift, ReferenceTimeIsAReparametrisationAndEveryLevelHasIt) {
  const sim::SimulatedPass& pass = DriftingMonth();
  const Dataset& d = pass.data;
  FitOptions opt;
  opt.estimate_bias_drift = true;
  const FitResult mean_t0 = Calibrate(d, opt);
  opt.bias_drift_reference_time_s = d.time_s[0];
  const FitResult start_t0 = Calibrate(d, opt);
  ASSERT_TRUE(start_t0.summary.IsUsable());
  EXPECT_EQ(start_t0.bias_drift_reference_time_s, d.time_s[0]);
  const double days = (mean_t0.bias_drift_reference_time_s - d.time_s[0]) / 86400.0;
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(start_t0.bias_drift_nT_per_day[a], mean_t0.bias_drift_nT_per_day[a], 1e-6);
    EXPECT_NEAR(start_t0.model.bias_nT[a] + start_t0.bias_drift_nT_per_day[a] * days,
                mean_t0.model.bias_nT[a], 1e-5);
    // b₀ at the start is less certain than at the mean time (the drift's σ enters).
    EXPECT_GT(start_t0.sigma[6 + a], mean_t0.sigma[6 + a]);
  }
  // The ladder: every level has the drift, lower levels hold S at 0; full wins by BIC.
  opt.bias_drift_reference_time_s = std::numeric_limits<double>::quiet_NaN();
  const std::vector<FitResult> levels = CompareModelLevels(d, opt);
  ASSERT_EQ(levels.size(), 4u);
  for (const FitResult& l : levels) {
    EXPECT_TRUE(l.has_bias_drift) << ToString(l.level);
    EXPECT_GT(l.holdout_rmse_nT, 0.0) << ToString(l.level);
    if (l.level != ModelLevel::kFull) {
      EXPECT_EQ(l.model.s_nT_per_unit.cwiseAbs().maxCoeff(), 0.0) << ToString(l.level);
      EXPECT_FALSE(l.estimated[9]) << ToString(l.level);
    }
    if (l.level == ModelLevel::kBias) {
      EXPECT_EQ(l.model.a, 1.0);
    }
  }
  EXPECT_EQ(levels.back().level, ModelLevel::kFull);
  EXPECT_EQ(SelectBestLevel(levels), 3);
}

TEST(BiasDrift, RefusedWithoutTimesAndBesideBinsOrTheVectorFit) {
  const sim::SimulatedPass& pass = DriftingMonth();
  Dataset d = pass.data.Slice(0, 2000);
  FitOptions opt;
  opt.estimate_bias_drift = true;
  d.time_s.resize(0);
  EXPECT_THROW(Calibrate(d, opt), InputError);
  opt.bias_drift_reference_time_s = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(opt.IsValid());
  opt.bias_drift_reference_time_s = 0.0;
  BinnedFitOptions bo;
  bo.fit = opt;
  std::string why;
  EXPECT_FALSE(bo.IsValid(&why));
  EXPECT_NE(why.find("drift"), std::string::npos) << why;
  VectorFitOptions vo;
  vo.scalar = opt;
  EXPECT_FALSE(vo.IsValid(&why));
  EXPECT_NE(why.find("drift"), std::string::npos) << why;
}

}  // namespace
}  // namespace magcal
