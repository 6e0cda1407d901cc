// The Levenberg–Marquardt driver on a problem with a known answer (an exponential decay fitted to
// its own exact samples) and on problems built to reach each stopping rule.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "../../src/estimation/levenberg_marquardt.h"

namespace magcal {
namespace {

using estimation_detail::LmOptions;
using estimation_detail::MinimizeLm;

struct Normal2 {
  Eigen::Matrix2d jtj = Eigen::Matrix2d::Zero();
  Eigen::Vector2d jtr = Eigen::Vector2d::Zero();
  double cost = 0.0;
  bool finite = true;
};

/// y(t) = A·exp(−k·t) sampled at t = 0, 0.25, ..., 5 from A = 3, k = 0.7; x = (A, k). Optional
/// bound k < k_max (the admissible set) and a Solve that always fails (a singular matrix).
struct DecayProblem {
  using State = Eigen::Vector2d;
  using Normal = Normal2;
  using Step = Eigen::Vector2d;
  double k_max = std::numeric_limits<double>::infinity();
  bool singular = false;

  Normal Evaluate(const State& x) const {
    Normal ne;
    for (int i = 0; i <= 20; ++i) {
      const double t = 0.25 * i;
      const double e = std::exp(-x[1] * t);
      const double r = x[0] * e - 3.0 * std::exp(-0.7 * t);
      const Eigen::Vector2d j(e, -x[0] * t * e);
      ne.jtj += j * j.transpose();
      ne.jtr += j * r;
      ne.cost += 0.5 * r * r;
    }
    ne.finite = std::isfinite(ne.cost);
    return ne;
  }
  bool Solve(const Normal& ne, double mu, Step* step) const {
    if (singular) return false;
    Eigen::Matrix2d damped = ne.jtj;
    damped.diagonal() += mu * ne.jtj.diagonal();
    *step = -damped.ldlt().solve(ne.jtr);
    return step->allFinite();
  }
  double PredictedDecrease(const Normal& ne, const Step& d) const {
    return -(ne.jtr.dot(d) + 0.5 * d.dot(ne.jtj * d));
  }
  State Apply(const State& x, const Step& d, double* step_norm, double* x_norm) const {
    *step_norm = d.norm();
    *x_norm = x.norm();
    return x + d;
  }
  bool Admissible(const State& x) const { return x[1] < k_max; }
};

TEST(LevenbergMarquardt, RecoversTheDecayFromItsExactSamples) {
  const auto run = MinimizeLm(DecayProblem{}, Eigen::Vector2d(1.0, 0.1), LmOptions{});
  EXPECT_EQ(run.summary.status, FitStatus::kConverged) << run.summary.message;
  EXPECT_NEAR(run.x[0], 3.0, 1e-7);
  EXPECT_NEAR(run.x[1], 0.7, 1e-7);
  EXPECT_LT(run.summary.final_cost, 1e-14);
  EXPECT_GT(run.summary.initial_cost, 1.0);
  EXPECT_GT(run.summary.iterations, 1);
  EXPECT_EQ(run.reflected_steps, 0);
}

// Progress: a report at the start (0 steps), one per trial step but the last, counting the
// steps, then one finished report with the summary's iteration count; the options' phase.
TEST(LevenbergMarquardt, ProgressCountsTheTrialStepsAndEndsOnce) {
  std::vector<Progress> seen;
  LmOptions o;
  o.phase = "fitting the decay";
  o.progress = [&seen](const Progress& p) { seen.push_back(p); };
  const auto run = MinimizeLm(DecayProblem{}, Eigen::Vector2d(1.0, 0.1), o);
  ASSERT_GT(run.summary.iterations, 2);
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(run.summary.iterations) + 1);
  for (std::size_t i = 0; i + 1 < seen.size(); ++i) {
    EXPECT_EQ(seen[i].done, i);
    EXPECT_FALSE(seen[i].finished);
  }
  EXPECT_TRUE(seen.back().finished);
  EXPECT_EQ(seen.back().done, static_cast<std::size_t>(run.summary.iterations));
  for (const Progress& p : seen) {
    EXPECT_EQ(p.phase, "fitting the decay");
    EXPECT_STREQ(p.unit, "iterations");
    EXPECT_EQ(p.total, 0u);
  }
  // The fit's options carry the callback and name the level.
  FitOptions fit;
  fit.level = ModelLevel::kBiasScale;
  fit.progress = o.progress;
  const LmOptions of = LmOptions::Of(fit);
  EXPECT_EQ(of.phase, "fitting, level bias-scale");
  EXPECT_TRUE(static_cast<bool>(of.progress));
}

TEST(LevenbergMarquardt, InadmissibleStepsAreRejectedAndCounted) {
  DecayProblem pb;
  pb.k_max = 0.5;  // the truth lies outside: the solution stays inside, at the bound's side
  const auto run = MinimizeLm(pb, Eigen::Vector2d(1.0, 0.1), LmOptions{});
  EXPECT_TRUE(run.summary.IsUsable()) << run.summary.message;
  EXPECT_LT(run.x[1], 0.5);
  EXPECT_GT(run.x[1], 0.4);
  EXPECT_GT(run.reflected_steps, 0);
}

TEST(LevenbergMarquardt, EachStoppingRuleGivesItsStatus) {
  DecayProblem singular;
  singular.singular = true;
  const auto s = MinimizeLm(singular, Eigen::Vector2d(1.0, 0.1), LmOptions{});
  EXPECT_EQ(s.summary.status, FitStatus::kFailed);
  EXPECT_EQ(s.summary.message, "the normal matrix is singular");
  EXPECT_EQ(s.x, Eigen::Vector2d(1.0, 0.1));

  const auto nan = MinimizeLm(DecayProblem{}, Eigen::Vector2d(NAN, 0.1), LmOptions{});
  EXPECT_EQ(nan.summary.status, FitStatus::kFailed);
  EXPECT_EQ(nan.summary.iterations, 0);

  LmOptions one;
  one.max_iterations = 1;
  const auto limited = MinimizeLm(DecayProblem{}, Eigen::Vector2d(1.0, 0.1), one);
  EXPECT_EQ(limited.summary.status, FitStatus::kMaxIterations);
  EXPECT_EQ(limited.summary.iterations, 1);
  EXPECT_LT(limited.summary.final_cost, limited.summary.initial_cost);

  // From the solution: no decrease is predicted.
  const auto at = MinimizeLm(DecayProblem{}, Eigen::Vector2d(3.0, 0.7), LmOptions{});
  EXPECT_EQ(at.summary.status, FitStatus::kConverged);
  EXPECT_EQ(at.summary.iterations, 1);
}

TEST(LevenbergMarquardt, InvalidOptionsAreABugOfTheCaller) {
  LmOptions bad;
  bad.max_iterations = 0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("max_iterations"), std::string::npos);
  EXPECT_THROW(MinimizeLm(DecayProblem{}, Eigen::Vector2d(1.0, 0.1), bad), std::logic_error);
  EXPECT_TRUE(LmOptions{}.IsValid());
  FitOptions fit;
  fit.max_iterations = 7;
  fit.parameter_tolerance = 1e-6;
  EXPECT_EQ(LmOptions::Of(fit).max_iterations, 7);
  EXPECT_EQ(LmOptions::Of(fit).parameter_tolerance, 1e-6);
}

TEST(LevenbergMarquardt, ModelAdmissibilityRefusesReflectedAxesAndRightAngles) {
  using estimation_detail::ModelAdmissible;
  SensorModel m = SensorModel::Identity(1);
  Eigen::VectorXd ext(NumParameters(1) + 1);
  ext.head(NumParameters(1)) = m.Pack();
  ext[NumParameters(1)] = 40000.0;
  EXPECT_TRUE(ModelAdmissible(ext, 1, true));
  m.b = -1.0;
  ext.head(NumParameters(1)) = m.Pack();
  EXPECT_FALSE(ModelAdmissible(ext, 1, false));
  m.b = 1.0;
  m.phi = 1.58;  // just past 90°
  ext.head(NumParameters(1)) = m.Pack();
  EXPECT_FALSE(ModelAdmissible(ext, 1, false));
  m.phi = 0.0;
  ext.head(NumParameters(1)) = m.Pack();
  ext[NumParameters(1)] = -5.0;
  EXPECT_FALSE(ModelAdmissible(ext, 1, true));  // R must be > 0 when it is estimated
  EXPECT_TRUE(ModelAdmissible(ext, 1, false));  // and is not looked at otherwise
}

}  // namespace
}  // namespace magcal
