// Many channels (K above kClosedFormMaxQuadraticChannels): the two-stage start (the constant
// closed form, then Gauss–Newton on bias and S with the shape held) leads the refinement to the
// truth, as the exact linear start does for few channels.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/closed_form.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

/// A simulated pass with its 4 panel currents and `extra` more channels (uniform 0..1 A, random
/// per sample) whose true S is zero: K = 4 + extra.
Dataset WithExtraChannels(const sim::SimulatedPass& pass, int extra) {
  Dataset d = pass.data;
  const int k0 = d.num_channels();
  d.aux.conservativeResize(k0 + extra, d.size());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int c = 0; c < extra; ++c) {
    d.aux_names.push_back("x" + std::to_string(c));
    for (Eigen::Index i = 0; i < d.size(); ++i) d.aux(k0 + c, i) = uni(rng);
  }
  return d;
}

TEST(ManyChannels, TwoStageStartReachesTheTruthWithin3Sigma) {
  sim::PassConfig cfg;
  cfg.duration_s = 20000.0;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const int extra = 20;
  const Dataset d = WithExtraChannels(pass, extra);
  ASSERT_GT(d.num_channels(), kClosedFormMaxQuadraticChannels);
  // The start alone is already close to the truth (far inside the refinement's basin).
  const ClosedFormResult start = ClosedFormStart(d, ModelLevel::kFull, ReferenceMode::kGiven);
  ASSERT_TRUE(start.ok) << start.message;
  EXPECT_LT((start.model.bias_nT - pass.truth.bias_nT).norm(), 200.0);
  EXPECT_LT(std::abs(start.model.a - pass.truth.a), 0.01);
  const FitResult fit = Calibrate(d);
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  EXPECT_FALSE(fit.HasErrors());
  Eigen::VectorXd truth = Eigen::VectorXd::Zero(fit.model.num_parameters());
  truth.head(pass.truth.num_parameters()) = pass.truth.Pack();  // extra channels: S = 0
  // 81 parameters against the truth: their normalised errors z behave as N(0, 1) — mean z²
  // near 1, at most ~1 % beyond 3σ (here: at most 2), none beyond 4σ.
  const Eigen::VectorXd p = fit.model.Pack();
  double z2 = 0.0;
  int beyond3 = 0, used = 0;
  for (int j = 0; j < truth.size(); ++j) {
    if (!(fit.sigma[j] > 0)) continue;
    const double z = (p[j] - truth[j]) / fit.sigma[j];
    EXPECT_LT(std::abs(z), 4.0) << fit.parameter_names[j];
    z2 += z * z;
    beyond3 += std::abs(z) > 3 ? 1 : 0;
    ++used;
  }
  ASSERT_EQ(used, truth.size());
  EXPECT_LE(beyond3, 2);
  EXPECT_GT(z2 / used, 0.6);
  EXPECT_LT(z2 / used, 1.5);
  EXPECT_NEAR(fit.rmse_after_nT / pass.noise_floor_nT, 1.0, 0.05);
}

}  // namespace
}  // namespace magcal
