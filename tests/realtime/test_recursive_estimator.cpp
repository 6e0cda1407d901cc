// The recursive estimator (EKF): its Jacobian against finite differences, convergence to the
// simulator's truth, covariance consistency (NEES within χ² bounds over a Monte Carlo set), and
// tracking of a bias drift that a constant-parameter fit averages away.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <iostream>
#include <random>

#include "magcal/core/error.h"
#include "magcal/realtime/recursive_estimator.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

// Feeds a whole pass to the filter, 1 s steps.
void FeedPass(const Dataset& data, RecursiveEstimator* ekf, Eigen::Index begin = 0,
              Eigen::Index end = -1) {
  if (end < 0) end = data.size();
  const int k = data.num_channels();
  for (Eigen::Index i = begin; i < end; ++i) {
    const double dt = i > 0 && data.time_s.size() ? data.time_s[i] - data.time_s[i - 1] : 1.0;
    ekf->Update(data.raw_nT.data() + 3 * i, k ? data.aux.data() + k * i : nullptr, data.ref_nT[i],
                dt);
  }
}

// A prior centred on a random draw around the truth, with the covariance it was drawn from: the
// situation of a filter started from a previous calibration of stated uncertainty.
RecursivePrior PerturbedPrior(const SensorModel& truth, double scale, std::mt19937_64* rng) {
  RecursivePrior prior =
      RecursivePrior::Default(truth.num_channels(), 10000.0 * scale, 5000.0 * scale);
  prior.covariance.topLeftCorner(6, 6) *= scale * scale;
  std::normal_distribution<double> normal;
  Eigen::VectorXd x = truth.Pack();
  for (Eigen::Index i = 0; i < x.size(); ++i)
    x[i] += std::sqrt(prior.covariance(i, i)) * normal(*rng);
  prior.model = SensorModel::Unpack(x);
  return prior;
}

double Nees(const RecursiveEstimator& ekf, const Eigen::VectorXd& truth) {
  const Eigen::VectorXd e = ekf.state() - truth;
  return e.dot(ekf.covariance().llt().solve(e));
}

// χ² quantile by the Wilson–Hilferty approximation (accurate to < 0.5 % for dof > 30).
double ChiSquareQuantile(double dof, double z) {
  const double c = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}

TEST(RecursiveEstimator, JacobianMatchesFiniteDifferences) {
  SensorModel m = sim::PassConfig::DefaultTruth();
  m.rho = 0.3;  // angles large enough that every trigonometric term matters
  m.phi = -0.2;
  m.lambda = 0.25;
  const Eigen::VectorXd x = m.Pack();
  const Eigen::Vector3d raw(23000.0, -31000.0, 17000.0);
  Eigen::VectorXd u(4);
  u << 0.3, -0.1, 0.45, 0.2;
  double h = 0;
  const Eigen::VectorXd jac = RecursiveEstimator::MeasurementJacobian(x, raw, u, &h);
  EXPECT_NEAR(h, m.Correct(raw, u).norm(), 1e-9 * h);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double step = i < 6 ? 1e-6 : 1e-2;
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += step;
    xm[i] -= step;
    const double fd = (SensorModel::Unpack(xp).Correct(raw, u).norm() -
                       SensorModel::Unpack(xm).Correct(raw, u).norm()) /
                      (2 * step);
    EXPECT_NEAR(jac[i], fd, 1e-6 * (std::abs(fd) + (i < 6 ? 1e4 : 1.0))) << "parameter " << i;
  }
}

TEST(RecursiveEstimator, ConvergesToTheTruthFromAPreviousCalibration) {
  sim::PassConfig cfg;
  cfg.seed = 11;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  std::mt19937_64 rng(3);
  RecursiveEstimatorOptions options;
  options.sensor_noise_nT = pass.noise_floor_nT;
  RecursiveEstimator ekf(PerturbedPrior(pass.truth, 0.1, &rng), options);
  const Eigen::VectorXd truth = pass.truth.Pack();
  const Eigen::VectorXd sigma0 = ekf.sigma();
  FeedPass(pass.data, &ekf);
  const Eigen::VectorXd e = ekf.state() - truth;
  const Eigen::VectorXd sigma = ekf.sigma();
  for (Eigen::Index i = 0; i < e.size(); ++i) {
    EXPECT_LT(std::abs(e[i]), 4.0 * sigma[i]) << "parameter " << i;
    EXPECT_LT(sigma[i], 0.2 * sigma0[i]) << "parameter " << i << " learned little";
  }
  // The bias is known to a few nT after a pass with 70 nT per-axis noise.
  EXPECT_LT(sigma.segment<3>(6).maxCoeff(), 20.0);
  // The innovations are as large as the filter predicts.
  EXPECT_NEAR(ekf.summary().mean_nis, 1.0, 0.1);
  EXPECT_EQ(ekf.summary().num_accepted, pass.data.size());
}

TEST(RecursiveEstimator, IteratedUpdateConvergesFromAWiderPrior) {
  // Three Gauss–Newton iterations per update (IEKF) from a prior three times wider than above.
  sim::PassConfig cfg;
  cfg.seed = 12;
  cfg.duration_s = 3000;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  std::mt19937_64 rng(4);
  RecursiveEstimatorOptions options;
  options.sensor_noise_nT = pass.noise_floor_nT;
  options.iterations = 3;
  RecursiveEstimator ekf(PerturbedPrior(pass.truth, 0.3, &rng), options);
  FeedPass(pass.data, &ekf);
  const Eigen::VectorXd e = ekf.state() - pass.truth.Pack();
  // Errors of tens of nT at most (the bias is a few µT); consistency is not asserted here.
  EXPECT_LT(e.segment<3>(6).cwiseAbs().maxCoeff(), 100.0);
  EXPECT_LT(e.head<3>().cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_NEAR(ekf.summary().mean_nis, 1.0, 0.15);
  EXPECT_EQ(ekf.summary().num_accepted, pass.data.size());
}

TEST(RecursiveEstimator, CovarianceIsConsistentOverAMonteCarloSet) {
  // 40 short runs (2000 samples) with different noise seeds and prior draws. Σ NEES over the
  // runs is χ² with 40·21 degrees of freedom if the covariance is right; two-sided 99 % bounds.
  constexpr int kRuns = 40;
  std::mt19937_64 rng(2024);
  double nees_sum = 0;
  int dof = 0;
  for (int run = 0; run < kRuns; ++run) {
    sim::PassConfig cfg;
    cfg.seed = 1000 + run;
    cfg.duration_s = 2000;
    const sim::SimulatedPass pass = sim::SimulatePass(cfg);
    RecursiveEstimatorOptions options;
    options.sensor_noise_nT = pass.noise_floor_nT;
    RecursiveEstimator ekf(PerturbedPrior(pass.truth, 0.1, &rng), options);
    FeedPass(pass.data, &ekf);
    nees_sum += Nees(ekf, pass.truth.Pack());
    dof += ekf.num_parameters();
  }
  std::cout << "NEES sum " << nees_sum << " over " << dof << " degrees of freedom; 99 % bounds ["
            << ChiSquareQuantile(dof, -2.576) << ", " << ChiSquareQuantile(dof, 2.576) << "]\n";
  EXPECT_GT(nees_sum, ChiSquareQuantile(dof, -2.576)) << "covariance too pessimistic";
  EXPECT_LT(nees_sum, ChiSquareQuantile(dof, 2.576)) << "covariance too optimistic";
}

TEST(RecursiveEstimator, TracksABiasDriftThatAConstantModelAveragesAway) {
  // A ramp of 1 µT over the pass on the x bias: raw_x += rate·t, the truth at time t is
  // bias_x(0) + rate·t. The filter with a bias random walk follows it; the same filter without
  // process noise (a recursive batch fit) ends near the average.
  sim::PassConfig cfg;
  cfg.seed = 5;
  sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const double rate_nT_per_s = 1000.0 / cfg.duration_s;
  const double t0 = pass.data.time_s[0];
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    pass.data.raw_nT(0, i) += rate_nT_per_s * (pass.data.time_s[i] - t0);
  }
  const double t_end = pass.data.time_s[pass.data.size() - 1] - t0;
  const double bias_end = pass.truth.bias_nT.x() + rate_nT_per_s * t_end;

  std::mt19937_64 rng(8);
  const RecursivePrior prior = PerturbedPrior(pass.truth, 0.1, &rng);
  RecursiveEstimatorOptions constant;
  constant.sensor_noise_nT = pass.noise_floor_nT;
  RecursiveEstimatorOptions drifting = constant;
  // Random walk sized to the drift: over the filter's memory τ the ramp moves rate·τ; a density
  // of q = 2 nT/√s lets the bias move ~q·√τ ≈ 60 nT in 900 s, as much as the ramp does.
  drifting.bias_random_walk_nT_per_sqrt_s = 2.0;
  RecursiveEstimator fixed(prior, constant), tracking(prior, drifting);
  FeedPass(pass.data, &fixed);
  FeedPass(pass.data, &tracking);

  const double err_tracking = tracking.state()[param::kBiasX] - bias_end;
  const double err_fixed = fixed.state()[param::kBiasX] - bias_end;
  std::cout << "bias_x at the end: truth " << bias_end << " nT; tracking error " << err_tracking
            << " nT (1σ " << tracking.sigma()[param::kBiasX] << "); constant-model error "
            << err_fixed << " nT (1σ " << fixed.sigma()[param::kBiasX] << ")\n";
  EXPECT_LT(std::abs(err_tracking), 3.0 * tracking.sigma()[param::kBiasX]);
  EXPECT_LT(std::abs(err_tracking), 100.0);  // a tenth of the drift
  EXPECT_GT(std::abs(err_fixed), 300.0);     // the constant model is off by about half the ramp
  EXPECT_GT(std::abs(err_fixed), 5.0 * fixed.sigma()[param::kBiasX]);
}

TEST(RecursiveEstimator, RejectsBadSamplesAndGatesOutliers) {
  RecursiveEstimatorOptions options;
  options.innovation_gate_sigma = 5.0;
  RecursiveEstimator ekf(RecursivePrior::Default(0, 100.0), options);
  const double raw[3] = {30000.0, 0.0, 0.0};
  EXPECT_EQ(ekf.Update(raw, nullptr, std::nan("")).status, UpdateStatus::kRejectedNonFinite);
  EXPECT_EQ(ekf.Update(raw, nullptr, -5.0).status, UpdateStatus::kRejectedNonFinite);
  const double zero[3] = {0.0, 0.0, 0.0};
  RecursiveEstimator at_zero(RecursivePrior::Default(0, 100.0), options);
  EXPECT_EQ(at_zero.Update(zero, nullptr, 30000.0).status, UpdateStatus::kRejectedDegenerate);
  // Predicted σ of the magnitude: sqrt(0.1²·30000² + 100² + 70²) ≈ 3000 nT; 60 µT off is gated.
  EXPECT_EQ(ekf.Update(raw, nullptr, 90000.0).status, UpdateStatus::kRejectedGate);
  EXPECT_EQ(ekf.Update(raw, nullptr, 30050.0).status, UpdateStatus::kAccepted);
  EXPECT_EQ(ekf.summary().num_samples, 4);
  EXPECT_EQ(ekf.summary().num_accepted, 1);
  EXPECT_EQ(ekf.summary().num_gated, 1);
  EXPECT_EQ(ekf.summary().num_non_finite, 2);
}

TEST(RecursiveEstimator, RefusesInvalidPriorsAndOptions) {
  RecursivePrior prior = RecursivePrior::Default(2);
  prior.covariance(0, 0) = -1.0;
  EXPECT_THROW(RecursiveEstimator{prior}, InputError);
  RecursiveEstimatorOptions options;
  options.sensor_noise_nT = 0.0;
  EXPECT_THROW(RecursiveEstimator(RecursivePrior::Default(2), options), InputError);
  RecursivePrior wrong = RecursivePrior::Default(2);
  wrong.covariance = Eigen::MatrixXd::Identity(9, 9);
  EXPECT_THROW(RecursiveEstimator{wrong}, InputError);
}

TEST(RecursiveEstimator, DynamicSizeMatchesFixedSize) {
  // K = 9 channels uses the dynamic-size core; K = 1 the fixed-size one. Embed the same
  // one-channel problem in both (8 idle channels at u = 0 only add untouched states).
  sim::PassConfig cfg;
  cfg.duration_s = 500;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  RecursivePrior p1 = RecursivePrior::Default(1, 1000.0, 500.0);
  RecursivePrior p9 = RecursivePrior::Default(9, 1000.0, 500.0);
  p1.model.bias_nT = p9.model.bias_nT = pass.truth.bias_nT;
  RecursiveEstimatorOptions options;
  options.sensor_noise_nT = pass.noise_floor_nT;
  RecursiveEstimator e1(p1, options), e9(p9, options);
  Eigen::VectorXd u9 = Eigen::VectorXd::Zero(9);
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    const double u1 = pass.data.aux(0, i);
    u9[0] = u1;
    e1.Update(pass.data.raw_nT.data() + 3 * i, &u1, pass.data.ref_nT[i]);
    e9.Update(pass.data.raw_nT.data() + 3 * i, u9.data(), pass.data.ref_nT[i]);
  }
  EXPECT_LT((e1.state() - e9.state().head(12)).norm(), 1e-6 * e1.state().norm());
  EXPECT_LT((e1.covariance() - e9.covariance().topLeftCorner(12, 12)).norm(),
            1e-6 * e1.covariance().norm());
}

}  // namespace
}  // namespace magcal
