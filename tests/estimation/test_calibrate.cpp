// Calibration of simulated passes against the simulator's truth.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/sim/simulator.h"
#include "test_helpers.h"

namespace magcal {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
using testing_support::ExpectedFloor;
using testing_support::VectorRmsError;

bool HasCode(const FitResult& fit, const std::string& code, DiagnosticSeverity sev) {
  for (const Diagnostic& d : fit.diagnostics) {
    if (d.code == code && d.severity == sev) return true;
  }
  return false;
}

class RaxPass : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { pass_ = new sim::SimulatedPass(sim::SimulatePass({})); }
  static void TearDownTestSuite() { delete pass_; }
  static sim::SimulatedPass* pass_;
};
sim::SimulatedPass* RaxPass::pass_ = nullptr;

TEST_F(RaxPass, FullModelReachesNoiseFloorAndTruthWithin3Sigma) {
  const sim::SimulatedPass& pass = *pass_;
  const FitResult fit = Calibrate(pass.data);
  ASSERT_EQ(fit.summary.status, FitStatus::kConverged) << fit.summary.BriefReport();
  EXPECT_FALSE(fit.HasErrors());
  EXPECT_EQ(fit.num_samples, pass.data.size());
  // Residual within 3 % of the noise floor.
  EXPECT_NEAR(fit.rmse_after_nT / pass.noise_floor_nT, 1.0, 0.03);
  EXPECT_NEAR(fit.rmse_all_nT / pass.noise_floor_nT, 1.0, 0.03);
  EXPECT_GT(fit.rmse_before_nT, 20 * pass.noise_floor_nT);
  // Every parameter within 3σ of the truth, by its own σ; σ's are not absurdly large either.
  const Eigen::VectorXd truth = pass.truth.Pack();
  const Eigen::VectorXd est = fit.model.Pack();
  ASSERT_EQ(est.size(), 21);
  for (int j = 0; j < 21; ++j) {
    ASSERT_TRUE(fit.estimated[static_cast<std::size_t>(j)]);
    ASSERT_GT(fit.sigma[j], 0.0);
    EXPECT_LT(std::abs(est[j] - truth[j]), 3 * fit.sigma[j]) << fit.parameter_names[j];
    EXPECT_LT(fit.sigma[j], 0.05 * std::abs(truth[j])) << fit.parameter_names[j];
  }
  // Calibrated vectors match the true sensor-frame field to the noise level (per axis).
  const double vec_rms = VectorRmsError(fit.model, pass);
  EXPECT_LT(vec_rms, 1.1 * pass.noise_floor_nT);
  EXPECT_GT(vec_rms, 0.9 * pass.noise_floor_nT);  // it cannot beat the noise
  // Covariance and correlation are consistent.
  for (int j = 0; j < 21; ++j) {
    EXPECT_NEAR(fit.covariance(j, j), fit.sigma[j] * fit.sigma[j], 1e-12 * fit.covariance(j, j));
    EXPECT_NEAR(fit.correlation(j, j), 1.0, 1e-12);
  }
  EXPECT_TRUE(fit.covariance.isApprox(fit.covariance.transpose()));
  EXPECT_LE(fit.correlation.cwiseAbs().maxCoeff(), 1.0 + 1e-9);
}

TEST_F(RaxPass, ConstantModelLeavesSeveralTimesLargerResidual) {
  FitOptions o;
  o.level = ModelLevel::kConstant;
  const FitResult nine = Calibrate(pass_->data, o);
  ASSERT_TRUE(nine.summary.IsUsable());
  // Springmann & Cutler's RAX pattern (903 -> 174 nT): the panel-current bias is invisible to the 9-parameter
  // model and stays in the residual.
  EXPECT_GT(nine.rmse_all_nT, 3.0 * pass_->noise_floor_nT);
  for (int j = 9; j < 21; ++j) {
    EXPECT_FALSE(nine.estimated[static_cast<std::size_t>(j)]);
    EXPECT_EQ(nine.sigma[j], 0.0);
    EXPECT_EQ(nine.model.Pack()[j], 0.0);
  }
}

TEST_F(RaxPass, CompareModelLevelsOrdersResidualsAndPrefersFullByBic) {
  const std::vector<FitResult> levels = CompareModelLevels(pass_->data);
  ASSERT_EQ(levels.size(), 4u);
  EXPECT_EQ(levels[0].level, ModelLevel::kBias);
  EXPECT_EQ(levels[3].level, ModelLevel::kFull);
  for (std::size_t i = 1; i < levels.size(); ++i) {
    EXPECT_LE(levels[i].rmse_all_nT, levels[i - 1].rmse_all_nT * (1 + 1e-9));
  }
  for (std::size_t i = 0; i + 1 < levels.size(); ++i) EXPECT_GT(levels[i].bic, levels[3].bic);
  // Hold-out: fitted on alternating blocks, evaluated on the others; near the floor only for
  // the full model.
  EXPECT_NEAR(levels[3].holdout_rmse_nT / pass_->noise_floor_nT, 1.0, 0.05);
  EXPECT_GT(levels[2].holdout_rmse_nT, 3.0 * pass_->noise_floor_nT);
}

TEST_F(RaxPass, TwoThreadsGiveTheSameFit) {
  FitOptions o;
  o.num_threads = 2;
  const FitResult a = Calibrate(pass_->data);
  const FitResult b = Calibrate(pass_->data, o);
  EXPECT_TRUE(a.model.Pack().isApprox(b.model.Pack(), 1e-9));
  EXPECT_NEAR(a.rmse_all_nT, b.rmse_all_nT, 1e-9 * a.rmse_all_nT);
}

TEST_F(RaxPass, AngularAccuracyOfTheFit) {
  const FitResult fit = Calibrate(pass_->data);
  // RMSE/|B| in rad shown in degrees: about 0.08° at 50 µT for 70 nT.
  EXPECT_NEAR(AngularAccuracyDeg(fit.rmse_after_nT, 50000.0),
              pass_->noise_floor_nT / 50000.0 / kDeg,
              0.03 * pass_->noise_floor_nT / 50000.0 / kDeg);
}

// --- Hard cases: no initial guess -------------------------------------------------------------

struct HardCase {
  const char* name;
  SensorModel truth;
};

std::vector<HardCase> HardCases() {
  std::vector<HardCase> cases;
  SensorModel base = sim::PassConfig::DefaultTruth();
  {
    SensorModel m = base;  // bias 5× the field magnitude (field 22–45 µT)
    m.bias_nT = Eigen::Vector3d(120000.0, -130000.0, 90000.0);
    cases.push_back({"bias_5x_field", m});
  }
  {
    SensorModel m = base;
    m.a = 0.5;
    m.b = 2.0;
    m.c = 1.3;
    cases.push_back({"scales_0.5_and_2", m});
  }
  {
    SensorModel m = base;
    m.rho = 15 * kDeg;
    m.phi = -15 * kDeg;
    m.lambda = 15 * kDeg;
    cases.push_back({"angles_15deg", m});
  }
  {
    SensorModel m = base;
    m.s_nT_per_unit << 10000.0, -10000.0, 8000.0, -9000.0,  //
        -10000.0, 9000.0, 10000.0, 7000.0,                  //
        8000.0, -7000.0, -10000.0, 10000.0;
    cases.push_back({"S_10uT_per_A", m});
  }
  {
    SensorModel m = base;  // all of them at once
    m.bias_nT = Eigen::Vector3d(120000.0, -130000.0, 90000.0);
    m.a = 0.5;
    m.b = 2.0;
    m.rho = 15 * kDeg;
    m.lambda = -15 * kDeg;
    m.s_nT_per_unit *= 4.0;
    cases.push_back({"all_together", m});
  }
  return cases;
}

TEST(HardCases, ClosedFormStartConvergesToNoiseFloor) {
  for (const HardCase& hc : HardCases()) {
    sim::PassConfig cfg;
    cfg.truth = hc.truth;
    cfg.duration_s = 6000;
    const sim::SimulatedPass pass = sim::SimulatePass(cfg);
    const FitResult fit = Calibrate(pass.data);
    ASSERT_TRUE(fit.summary.IsUsable()) << hc.name << ": " << fit.summary.BriefReport();
    EXPECT_NEAR(fit.rmse_all_nT / ExpectedFloor(pass), 1.0, 0.03) << hc.name;
    const Eigen::VectorXd truth = hc.truth.Pack();
    const Eigen::VectorXd est = fit.model.Pack();
    for (int j = 0; j < truth.size(); ++j) {
      EXPECT_LT(std::abs(est[j] - truth[j]), 4 * fit.sigma[j]) << hc.name << " " << j;
    }
  }
}

TEST(HardCases, StartFromIdentityFailsOnSome) {
  int failures = 0;
  for (const HardCase& hc : HardCases()) {
    sim::PassConfig cfg;
    cfg.truth = hc.truth;
    cfg.duration_s = 6000;
    const sim::SimulatedPass pass = sim::SimulatePass(cfg);
    FitOptions o;
    o.start_from_identity = true;
    const FitResult fit = Calibrate(pass.data, o);
    const bool reached = fit.summary.IsUsable() && fit.rmse_all_nT < 1.03 * ExpectedFloor(pass);
    failures += reached ? 0 : 1;
  }
  EXPECT_GE(failures, 1);
}

// --- Outliers ---------------------------------------------------------------------------------

TEST(Outliers, RobustFitStaysNearFloorAndReportsThem) {
  sim::SimulatedPass pass = sim::SimulatePass({});
  const Eigen::Index n = pass.data.size();
  std::mt19937 rng(11);
  std::uniform_int_distribution<Eigen::Index> pick(0, n - 1);
  std::uniform_int_distribution<int> axis(0, 2);
  std::uniform_real_distribution<double> size(3000.0, 8000.0);
  std::set<Eigen::Index> injected;
  while (static_cast<Eigen::Index>(injected.size()) < n / 20) injected.insert(pick(rng));
  for (Eigen::Index i : injected) {
    pass.data.raw_nT(axis(rng), i) += (rng() % 2 ? 1.0 : -1.0) * size(rng);
  }
  Dataset clean;  // the clean samples, to evaluate the fit on
  std::vector<Eigen::Index> clean_idx;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!injected.count(i)) clean_idx.push_back(i);
  }
  for (LossFunction loss : {LossFunction::kHuber, LossFunction::kCauchy}) {
    FitOptions o;
    o.loss = loss;
    const FitResult fit = Calibrate(pass.data, o);
    ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
    const Eigen::VectorXd r = MagnitudeResiduals(fit.model, pass.data);
    double ss = 0;
    for (Eigen::Index i : clean_idx) ss += r[i] * r[i];
    const double clean_rmse = std::sqrt(ss / static_cast<double>(clean_idx.size()));
    EXPECT_LT(clean_rmse, 1.10 * pass.noise_floor_nT) << ToString(loss);
    // Reported outliers: most of the injected ones (those that change |B| by more than the
    // outlier threshold must all be found), few false ones.
    const std::set<Eigen::Index> reported(fit.outliers.begin(), fit.outliers.end());
    int hits = 0, false_hits = 0, detectable = 0, detectable_found = 0;
    const Eigen::VectorXd r_true = MagnitudeResiduals(pass.truth, pass.data);
    for (Eigen::Index i : reported) (injected.count(i) ? hits : false_hits)++;
    for (Eigen::Index i : injected) {
      if (std::abs(r_true[i]) > 8 * pass.noise_floor_nT) {
        ++detectable;
        detectable_found += reported.count(i) ? 1 : 0;
      }
    }
    EXPECT_GT(hits, 0.6 * static_cast<double>(injected.size())) << ToString(loss);
    EXPECT_EQ(detectable_found, detectable) << ToString(loss);
    EXPECT_LT(false_hits, 0.002 * static_cast<double>(n)) << ToString(loss);
    EXPECT_TRUE(HasCode(fit, "outliers", DiagnosticSeverity::kWarning));
  }
  // Plain least squares is pulled away by the same outliers (what the robust loss is for).
  const FitResult ls = Calibrate(pass.data);
  const Eigen::VectorXd r = MagnitudeResiduals(ls.model, pass.data);
  double ss = 0;
  for (Eigen::Index i : clean_idx) ss += r[i] * r[i];
  EXPECT_GT(std::sqrt(ss / static_cast<double>(clean_idx.size())), 1.10 * pass.noise_floor_nT);
}

// --- Ground data: unknown constant field -------------------------------------------------------

TEST(Ground, UnknownConstantFieldRecoversOffsetsAndScales) {
  sim::PassConfig cfg;
  cfg.truth.s_nT_per_unit.setZero();
  cfg.duration_s = 3000;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg, testing_support::GroundField);
  Dataset ground;
  ground.raw_nT = pass.data.raw_nT;
  ground.source = "ground";
  for (ModelLevel level : {ModelLevel::kBiasScale, ModelLevel::kConstant}) {
    FitOptions o;
    o.reference = ReferenceMode::kUnknownConstant;
    o.level = level;
    sim::PassConfig c2 = cfg;
    if (level == ModelLevel::kBiasScale) c2.truth.rho = c2.truth.phi = c2.truth.lambda = 0.0;
    const sim::SimulatedPass p2 = sim::SimulatePass(c2, testing_support::GroundField);
    ground.raw_nT = p2.data.raw_nT;
    const FitResult fit = Calibrate(ground, o);
    ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
    EXPECT_FALSE(fit.HasErrors());
    // Convention a = 1: the shape is T/a, the field a·|B|.
    const SensorModel& t = c2.truth;
    EXPECT_EQ(fit.model.a, 1.0);
    EXPECT_EQ(fit.sigma[param::kA], 0.0);
    EXPECT_NEAR(fit.model.b, t.b / t.a, 3 * fit.sigma[param::kB]);
    EXPECT_NEAR(fit.model.c, t.c / t.a, 3 * fit.sigma[param::kC]);
    EXPECT_NEAR(fit.reference_nT, t.a * 48500.0, 3 * fit.reference_sigma_nT);
    EXPECT_GT(fit.reference_sigma_nT, 0.0);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(fit.model.bias_nT[a], t.bias_nT[a], 3 * fit.sigma[param::kBiasX + a]);
      EXPECT_LT(fit.sigma[param::kBiasX + a], 20.0);
    }
    EXPECT_LT(fit.sigma[param::kB], 1e-3);
    EXPECT_NEAR(fit.rmse_all_nT / ExpectedFloor(p2), 1.0, 0.05);
  }
}

TEST(Ground, KnownConstantFieldRecoversAbsoluteScale) {
  sim::PassConfig cfg;
  cfg.truth.s_nT_per_unit.setZero();
  cfg.duration_s = 3000;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg, testing_support::GroundField);
  Dataset ground;
  ground.raw_nT = pass.data.raw_nT;
  ground.ref_nT = Eigen::VectorXd::Constant(ground.size(), 48500.0);
  FitOptions o;
  o.level = ModelLevel::kConstant;
  const FitResult fit = Calibrate(ground, o);
  ASSERT_TRUE(fit.summary.IsUsable());
  const Eigen::VectorXd truth = pass.truth.Pack();
  for (int j = 0; j < 9; ++j) {
    EXPECT_LT(std::abs(fit.model.Pack()[j] - truth[j]), 3 * fit.sigma[j]) << j;
  }
}

}  // namespace
}  // namespace magcal
