// TrackDataset: started by a warm-up batch fit, the filter converges to the batch fit of the
// whole pass (within its 2σ) and stays consistent with the simulator's truth.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <iostream>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/realtime/track.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

TEST(Track, ConvergesToTheBatchFitWithinItsTwoSigma) {
  sim::PassConfig cfg;
  cfg.seed = 21;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const FitResult batch = Calibrate(pass.data);
  ASSERT_TRUE(batch.summary.IsUsable()) << batch.summary.message;

  TrackOptions options;
  options.filter.sensor_noise_nT = pass.noise_floor_nT;
  options.output_interval_s = 0;  // every sample
  options.warmup_samples = 600;
  // The first sample from which every parameter stays within the batch fit's 2σ.
  Eigen::Index converged_at = -1;
  const Eigen::VectorXd target = batch.model.Pack();
  auto within = [&](const TrackRow& row) {
    return ((row.state - target).cwiseAbs().array() < 2.0 * batch.sigma.array()).all();
  };
  const TrackSummary s = TrackDataset(pass.data, nullptr, options, [&](const TrackRow& row) {
    if (within(row)) {
      if (converged_at < 0) converged_at = row.sample;
    } else {
      converged_at = -1;
    }
  });
  ASSERT_EQ(s.status, TrackStatus::kOk) << s.message;
  EXPECT_EQ(s.warmup_samples_used, 600);
  EXPECT_EQ(s.filter.num_accepted, pass.data.size() - 600);
  std::cout << "within the batch fit's 2 sigma from sample " << converged_at << " of "
            << pass.data.size() << "\n";
  ASSERT_GE(converged_at, 0) << "never within the batch fit's 2 sigma at the end";
  EXPECT_LT(converged_at, pass.data.size() * 3 / 4);
  // And the filter's own 1σ agrees with the batch fit's (same information) to 20 %.
  for (Eigen::Index i = 0; i < target.size(); ++i) {
    EXPECT_NEAR(s.final_sigma[i], batch.sigma[i], 0.2 * batch.sigma[i]) << "parameter " << i;
  }
}

TEST(Track, WarmStartedFilterIsConsistentWithTheTruth) {
  // NEES at the end of 30 short passes (warm-up 400 + 1100 filtered samples), Σ ~ χ²(30·21).
  constexpr int kRuns = 30;
  double nees_sum = 0;
  int dof = 0;
  for (int run = 0; run < kRuns; ++run) {
    sim::PassConfig cfg;
    cfg.seed = 500 + run;
    cfg.duration_s = 1500;
    const sim::SimulatedPass pass = sim::SimulatePass(cfg);
    TrackOptions options;
    options.filter.sensor_noise_nT = pass.noise_floor_nT;
    options.warmup_samples = 400;
    const TrackSummary s = TrackDataset(pass.data, nullptr, options, {});
    ASSERT_EQ(s.status, TrackStatus::kOk) << s.message;
    const Eigen::VectorXd e = s.final_model.Pack() - pass.truth.Pack();
    nees_sum += e.dot(s.final_covariance.llt().solve(e));
    dof += static_cast<int>(e.size());
  }
  const double c = 2.0 / (9.0 * dof);
  const double lo = dof * std::pow(1.0 - c - 2.576 * std::sqrt(c), 3.0);
  const double hi = dof * std::pow(1.0 - c + 2.576 * std::sqrt(c), 3.0);
  std::cout << "warm-started NEES sum " << nees_sum << " over " << dof << " dof; 99 % bounds ["
            << lo << ", " << hi << "]\n";
  EXPECT_GT(nees_sum, lo);
  EXPECT_LT(nees_sum, hi);
}

TEST(Track, EmitsAtTheRequestedRateAndWritesCsv) {
  sim::PassConfig cfg;
  cfg.duration_s = 1200;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const RecursivePrior prior = RecursivePrior::FromCalibration(
      pass.truth, RecursivePrior::Default(4, 1000.0, 500.0).covariance * 0.01);
  TrackOptions options;
  options.filter.sensor_noise_nT = pass.noise_floor_nT;
  options.output_interval_s = 100.0;
  std::vector<TrackRow> rows;
  const TrackSummary s =
      TrackDataset(pass.data, &prior, options, [&](const TrackRow& r) { rows.push_back(r); });
  ASSERT_EQ(s.status, TrackStatus::kOk);
  EXPECT_EQ(s.start, "prior");
  // Samples at 1 Hz from t0: rows at t0, t0+100, ..., t0+1100 and the last sample (t0+1199).
  ASSERT_EQ(rows.size(), 13u);
  EXPECT_EQ(rows.back().sample, pass.data.size() - 1);
  EXPECT_NEAR(rows[1].time_s - rows[0].time_s, 100.0, 1e-9);
  const std::string header = TrackCsvHeader(pass.data.aux_names);
  const std::string line = TrackCsvRow(rows.back());
  auto count = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  EXPECT_EQ(count(header), count(line));
  EXPECT_EQ(count(header), 2 + 2 * 21 + 3 - 1);
  EXPECT_NE(header.find("sigma_bias_x_nT"), std::string::npos);
}

TEST(Track, RefusesDataWithoutReferenceOrWithOtherChannels) {
  sim::PassConfig cfg;
  cfg.duration_s = 100;
  sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const RecursivePrior prior = RecursivePrior::Default(2);
  EXPECT_THROW(TrackDataset(pass.data, &prior, {}, {}), InputError);
  pass.data.ref_nT.resize(0);
  EXPECT_THROW(TrackDataset(pass.data, nullptr, {}, {}), InputError);
}

}  // namespace
}  // namespace magcal
