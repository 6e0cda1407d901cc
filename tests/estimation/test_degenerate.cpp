// Degenerate data must be refused or flagged with the right reason.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/diagnostics.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

const Diagnostic* Find(const FitResult& fit, const std::string& code) {
  for (const Diagnostic& d : fit.diagnostics) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

class Degenerate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::PassConfig cfg;
    cfg.duration_s = 4000;
    pass_ = new sim::SimulatedPass(sim::SimulatePass(cfg));
  }
  static void TearDownTestSuite() { delete pass_; }
  static sim::SimulatedPass* pass_;
};
sim::SimulatedPass* Degenerate::pass_ = nullptr;

TEST_F(Degenerate, HealthyPassHasNoErrorOrCoverageWarning) {
  // The control case: the checks below must not fire on good data.
  const FitResult fit = Calibrate(pass_->data);
  EXPECT_EQ(fit.summary.status, FitStatus::kConverged);
  EXPECT_FALSE(fit.HasErrors());
  for (const Diagnostic& d : fit.diagnostics) {
    EXPECT_EQ(d.severity, DiagnosticSeverity::kInfo) << d.code << ": " << d.message;
  }
}

TEST_F(Degenerate, ChannelThatNeverChangesIsRefusedAndNamed) {
  Dataset d = pass_->data;
  d.aux.row(2).setConstant(0.25);  // i_py stuck
  const FitResult fit = Calibrate(d);
  EXPECT_EQ(fit.summary.status, FitStatus::kRefused);
  const Diagnostic* diag = Find(fit, "channel_excitation");
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kError);
  EXPECT_NE(diag->message.find("i_py"), std::string::npos) << diag->message;
  EXPECT_EQ(diag->message.find("i_px"), std::string::npos) << diag->message;
  // The constant model does not use the channels: no refusal.
  FitOptions o;
  o.level = ModelLevel::kConstant;
  EXPECT_NE(Calibrate(d, o).summary.status, FitStatus::kRefused);
}

TEST_F(Degenerate, IdenticalChannelsAreRefusedAndThePairNamed) {
  Dataset d = pass_->data;
  d.aux.row(3) = d.aux.row(1);  // i_ny duplicates i_nx
  const FitResult fit = Calibrate(d);
  EXPECT_EQ(fit.summary.status, FitStatus::kRefused);
  const Diagnostic* diag = Find(fit, "collinear_channels");
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kError);
  EXPECT_NE(diag->message.find("i_nx"), std::string::npos);
  EXPECT_NE(diag->message.find("i_ny"), std::string::npos);
  EXPECT_NEAR(diag->value, 1.0, 1e-12);
}

TEST_F(Degenerate, ScaledCopyOfAChannelIsAlsoCollinear) {
  Dataset d = pass_->data;
  d.aux.row(0) = 2.0 * d.aux.row(2).array() + 0.1;
  const FitResult fit = Calibrate(d);
  EXPECT_EQ(fit.summary.status, FitStatus::kRefused);
  ASSERT_NE(Find(fit, "collinear_channels"), nullptr);
}

TEST(DegenerateCoverage, SmallArcOfDirectionsIsRefused) {
  // No tumbling, a few minutes of orbit: the field direction sweeps a short arc.
  sim::PassConfig cfg;
  cfg.body_rate0_deg_s = Eigen::Vector3d(0.0, 0.0, 0.0);
  cfg.duration_s = 400;
  cfg.truth.s_nT_per_unit.setZero();
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions o;
  o.level = ModelLevel::kConstant;
  const FitResult fit = Calibrate(pass.data, o);
  EXPECT_EQ(fit.summary.status, FitStatus::kRefused);
  const Diagnostic* diag = Find(fit, "coverage");
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kError);
  EXPECT_LT(diag->value, diagnostic_thresholds::kCoverageEigenError);
}

TEST(DegenerateCoverage, PlanarRotationIsRefused) {
  // Spin about the z axis only (a principal axis: no nutation): directions in one cone/plane.
  sim::PassConfig cfg;
  cfg.body_rate0_deg_s = Eigen::Vector3d(0.0, 0.0, 6.0);
  cfg.duration_s = 600;
  cfg.truth.s_nT_per_unit.setZero();
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions o;
  o.level = ModelLevel::kConstant;
  const FitResult fit = Calibrate(pass.data, o);
  EXPECT_EQ(fit.summary.status, FitStatus::kRefused) << fit.summary.BriefReport();
  EXPECT_TRUE(fit.HasErrors());
  EXPECT_FALSE(fit.summary.IsUsable());
  const Diagnostic* diag = Find(fit, "coverage");
  ASSERT_NE(diag, nullptr) << "min eigenvalue not flagged";
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kError);
  EXPECT_LT(diag->value, diagnostic_thresholds::kCoverageEigenError);
  // The least-covered axis is the spin axis z (the direction's z component never changes).
  const DirectionCoverage cov = ComputeDirectionCoverage(pass.truth, pass.data);
  EXPECT_GT(std::abs(cov.least_covered_axis.z()), 0.9) << cov.least_covered_axis.transpose();
}

TEST_F(Degenerate, FewerSamplesThanParametersIsRefused) {
  const Dataset d = pass_->data.Slice(0, 15);
  const FitResult fit = Calibrate(d);
  EXPECT_EQ(fit.summary.status, FitStatus::kRefused);
  const Diagnostic* diag = Find(fit, "too_few_samples");
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kError);
  EXPECT_EQ(diag->value, 15.0);
  EXPECT_GE(diag->threshold, 21.0);
}

TEST_F(Degenerate, NonFiniteValueThrowsInputErrorNamingTheSample) {
  Dataset d = pass_->data;
  d.source = "pass.csv";
  d.raw_nT(1, 17) = std::numeric_limits<double>::quiet_NaN();
  try {
    Calibrate(d);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "pass.csv");
    EXPECT_EQ(e.column(), "field y");
    EXPECT_NE(e.message().find("sample 18"), std::string::npos) << e.what();
  }
  Dataset d2 = pass_->data;
  d2.aux(0, 5) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Calibrate(d2), InputError);
}

TEST_F(Degenerate, MissingReferenceAndBadOptionsThrow) {
  Dataset d = pass_->data;
  d.ref_nT.resize(0);
  EXPECT_THROW(Calibrate(d), InputError);
  FitOptions o;
  o.max_iterations = 0;
  EXPECT_THROW(Calibrate(pass_->data, o), InputError);
}

TEST(DegenerateImprovement, AlreadyCalibratedSensorIsFlagged) {
  sim::PassConfig cfg;
  cfg.duration_s = 3000;
  cfg.truth = SensorModel::Identity(4);
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions o;
  o.level = ModelLevel::kBias;
  const FitResult fit = Calibrate(pass.data, o);
  EXPECT_TRUE(fit.summary.IsUsable());
  const Diagnostic* diag = Find(fit, "no_improvement");
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kWarning);
}

TEST_F(Degenerate, WrongReferenceIsNotSilentlyAccepted) {
  // A reference that has nothing to do with the data (a constant 10 µT instead of 22–45 µT
  // varying): the fit converges by scaling the sensor down by about 4, cannot reach the noise
  // floor, and must say why it is not to be trusted.
  Dataset d = pass_->data;
  d.ref_nT.setConstant(10000.0);
  const FitResult fit = Calibrate(d);
  EXPECT_GT(fit.rmse_after_nT, 5 * pass_->noise_floor_nT);
  EXPECT_EQ(fit.summary.status, FitStatus::kConverged);
  const Diagnostic* diag = Find(fit, "scale_factors");
  ASSERT_NE(diag, nullptr) << "an implausible scale was not flagged";
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kWarning);
  EXPECT_GT(diag->value, diagnostic_thresholds::kScaleFactorWarn);
  EXPECT_NE(diag->message.find("reference"), std::string::npos) << diag->message;
  // The healthy fit of the same data does not raise it.
  EXPECT_EQ(Find(Calibrate(pass_->data), "scale_factors"), nullptr);
}

TEST_F(Degenerate, MaxIterationsIsReported) {
  FitOptions o;
  o.max_iterations = 1;
  o.start_from_identity = true;
  const FitResult fit = Calibrate(pass_->data, o);
  EXPECT_EQ(fit.summary.status, FitStatus::kMaxIterations);
  const Diagnostic* diag = Find(fit, "convergence");
  ASSERT_NE(diag, nullptr);
  EXPECT_EQ(diag->severity, DiagnosticSeverity::kWarning);
}

TEST(CoverageCells, EqualAreaCellsOfUniformDirections) {
  // 72 equal-area cells: a uniform sample on the sphere fills each with ~1/72 of the points.
  std::vector<int> count(72, 0);
  const int n = 72000;
  for (int i = 0; i < n; ++i) {
    // Fibonacci sphere: near-uniform deterministic points.
    const double z = 1.0 - (2.0 * i + 1.0) / n;
    const double phi = i * 2.399963229728653;
    const double r = std::sqrt(1 - z * z);
    ++count[static_cast<std::size_t>(
        CoverageCell(Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z)))];
  }
  for (int c : count) EXPECT_NEAR(c, n / 72, 0.05 * n / 72);
}

}  // namespace
}  // namespace magcal
