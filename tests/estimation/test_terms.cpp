// The model terms: time shift and temperature scale. Jacobians of the accumulated normal
// equations against central differences of the residual; recovery of simulated truths; the
// diagnostics that flag a term left out.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../../src/estimation/normal_equations.h"
#include "../../src/estimation/terms.h"
#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/sim/simulator.h"
#include "test_helpers.h"

namespace magcal {
namespace {

using estimation_detail::Accumulate;
using estimation_detail::ExtLayout;
using estimation_detail::Problem;
using estimation_detail::TermResidual;
using estimation_detail::TermSetup;
using estimation_detail::TermValues;
using testing_support::ExpectedFloor;

bool Has(const FitResult& fit, const std::string& code) {
  for (const Diagnostic& d : fit.diagnostics) {
    if (d.code == code) return true;
  }
  return false;
}

/// Irregularly sampled smooth channels (the last one a temperature in °C).
Dataset SmoothData(Eigen::Index n, int k) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(0.6, 1.4);
  Dataset d;
  d.time_s.resize(n);
  d.raw_nT = Eigen::Matrix3Xd::Random(3, n) * 40000.0;
  d.aux.resize(k, n);
  d.ref_nT = (Eigen::VectorXd::Random(n).array() + 2.0) * 15000.0;
  double t = 1000.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    d.time_s[i] = t;
    for (int c = 0; c < k - 1; ++c) d.aux(c, i) = 0.3 + 0.25 * std::sin(0.2 * (c + 1) * t + c);
    d.aux(k - 1, i) = 20.0 + 15.0 * std::sin(0.01 * t);
    t += jitter(rng);
  }
  for (int c = 0; c < k; ++c) d.aux_names.push_back("u" + std::to_string(c));
  return d;
}

/// ∂r/∂p by central differences of TermResidual over the extended vector.
Eigen::MatrixXd NumericJacobian(const Dataset& d, const TermSetup& setup,
                                const Eigen::VectorXd& ext, const std::vector<int>& free,
                                bool unknown_ref) {
  const ExtLayout layout{NumParameters(d.num_channels())};
  auto residuals = [&](const Eigen::VectorXd& e) {
    const SensorModel m = SensorModel::Unpack(e.head(layout.np));
    const TermResidual res(m, setup, TermValues::FromExt(e, layout), d);
    Eigen::VectorXd r(d.size());
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      r[i] = res.Evaluate(i, unknown_ref ? e[layout.R()] : d.ref_nT[i]);
    }
    return r;
  };
  Eigen::MatrixXd j(d.size(), static_cast<Eigen::Index>(free.size()));
  for (std::size_t c = 0; c < free.size(); ++c) {
    const int p = free[c];
    double h = 1e-6 * std::max(1.0, std::abs(ext[p]));
    if (p == layout.Tau()) h = 1e-5;
    if (p >= layout.K(0) && p <= layout.K(2)) h = 1e-8;
    Eigen::VectorXd plus = ext, minus = ext;
    plus[p] += h;
    minus[p] -= h;
    j.col(static_cast<Eigen::Index>(c)) = (residuals(plus) - residuals(minus)) / (2 * h);
  }
  return j;
}

void ExpectJacobianMatches(bool shift, bool temp, bool unknown_ref) {
  const int k = 3;
  const Dataset d = SmoothData(600, k);
  const ExtLayout layout{NumParameters(k)};
  TermSetup setup;
  if (shift) setup.shift = true;
  if (temp) {
    setup.temperature_channel = k - 1;
    setup.temperature_reference_degC = 18.0;
  }
  Eigen::VectorXd ext = Eigen::VectorXd::Zero(layout.size());
  SensorModel m = SensorModel::Identity(k);
  m.a = 1.05, m.b = 0.93, m.c = 1.11, m.rho = 0.05, m.phi = -0.08, m.lambda = 0.11;
  m.bias_nT = Eigen::Vector3d(3000.0, -2000.0, 1000.0);
  for (int c = 0; c < k; ++c)
    m.s_nT_per_unit.col(c) = Eigen::Vector3d(1000.0 * (c + 1), -700.0, 300.0);
  ext.head(layout.np) = m.Pack();
  ext[layout.R()] = 30000.0;
  ext[layout.Tau()] = 0.37;
  ext.segment<3>(layout.K(0)) = Eigen::Vector3d(2e-4, -1.5e-4, 3e-4);
  const DatasetView view(d);
  Problem pb;
  pb.data = &view;
  pb.unknown_reference = unknown_ref;
  pb.terms = setup;
  for (int j = unknown_ref ? 1 : 0; j < layout.np; ++j) pb.free.push_back(j);
  if (unknown_ref) pb.free.push_back(layout.R());
  if (shift) pb.free.push_back(layout.Tau());
  if (temp) {
    for (int a = 0; a < 3; ++a) pb.free.push_back(layout.K(a));
  }
  const Eigen::MatrixXd j = NumericJacobian(d, setup, ext, pb.free, unknown_ref);
  const SensorModel model = SensorModel::Unpack(ext.head(layout.np));
  const TermResidual res(model, setup, TermValues::FromExt(ext, layout), d);
  Eigen::VectorXd r(d.size());
  for (Eigen::Index i = 0; i < d.size(); ++i)
    r[i] = res.Evaluate(i, unknown_ref ? ext[layout.R()] : d.ref_nT[i]);
  const auto ne = Accumulate(pb, model, ext[layout.R()], true, TermValues::FromExt(ext, layout));
  ASSERT_TRUE(ne.finite);
  EXPECT_NEAR(ne.cost, 0.5 * r.squaredNorm(), 1e-9 * ne.cost);
  const Eigen::MatrixXd jtj = j.transpose() * j;
  const Eigen::VectorXd jtr = j.transpose() * r;
  for (Eigen::Index a = 0; a < jtj.rows(); ++a) {
    EXPECT_NEAR(ne.jtr[a], jtr[a], 1e-5 * std::sqrt(jtj(a, a)) * r.norm())
        << "parameter " << pb.free[a];
    for (Eigen::Index b = 0; b < jtj.cols(); ++b) {
      EXPECT_NEAR(ne.jtj(a, b), jtj(a, b), 1e-5 * std::sqrt(jtj(a, a) * jtj(b, b)))
          << pb.free[a] << "," << pb.free[b];
    }
  }
}

TEST(TermJacobian, TimeShiftMatchesCentralDifferences) {
  ExpectJacobianMatches(true, false, false);
}
TEST(TermJacobian, TemperatureScaleMatchesCentralDifferences) {
  ExpectJacobianMatches(false, true, false);
}
TEST(TermJacobian, BothTermsWithUnknownReferenceMatchCentralDifferences) {
  ExpectJacobianMatches(true, true, true);
}

TEST(TermInterpolation, CubicHermiteIsExactOnACubicAndSmoothAcrossKnots) {
  Dataset d;
  const int n = 40;
  d.time_s.resize(n);
  d.aux.resize(1, n);
  d.raw_nT = Eigen::Matrix3Xd::Zero(3, n);
  for (int i = 0; i < n; ++i) {
    d.time_s[i] = i * 0.5 + 0.1 * (i % 3);
    d.aux(0, i) = 2.0 * d.time_s[i] - 1.0;  // linear: the Catmull–Rom interpolant is exact
  }
  double u = 0, du = 0;
  for (double t : {3.33, 7.01, 12.9, -0.5, 25.0}) {
    estimation_detail::InterpolateChannels(d, 5, t, &u, &du);
    EXPECT_NEAR(u, 2.0 * t - 1.0, 1e-12) << t;
    EXPECT_NEAR(du, 2.0, 1e-12) << t;
  }
}

sim::PassConfig TumblingPass() {
  sim::PassConfig cfg;
  cfg.body_rate0_deg_s = Eigen::Vector3d(4.0, -3.0, 10.0);  // fast-changing panel currents
  return cfg;
}

TEST(TimeShift, RecoveredWithin3SigmaAndFlaggedWhenLeftOut) {
  sim::PassConfig cfg = TumblingPass();
  cfg.time_shift_s = 0.35;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const double floor = ExpectedFloor(pass);
  // Without the term: the residual stays above the floor and the lag is suspected.
  const FitResult plain = Calibrate(pass.data);
  ASSERT_TRUE(plain.summary.IsUsable());
  EXPECT_GT(plain.rmse_after_nT, 1.05 * floor);
  EXPECT_TRUE(Has(plain, "time_shift_suspected"));
  // With it: τ within 3σ, the residual at the floor, no lag suspected. The eclipse steps of the
  // currents cannot be interpolated between 1 Hz samples (the few samples at each step would
  // pull τ by 4σ under squared loss): a robust loss leaves them out.
  FitOptions opt;
  opt.estimate_time_shift = true;
  opt.loss = LossFunction::kHuber;
  const FitResult fit = Calibrate(pass.data, opt);
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  EXPECT_FALSE(fit.HasErrors());
  ASSERT_GT(fit.time_shift_sigma_s, 0.0);
  EXPECT_LT(fit.time_shift_sigma_s, 0.05);
  EXPECT_LT(std::abs(fit.time_shift_s - 0.35), 3 * fit.time_shift_sigma_s)
      << fit.time_shift_s << " +/- " << fit.time_shift_sigma_s;
  EXPECT_NEAR(fit.rmse_after_nT / floor, 1.0, 0.03);
  EXPECT_FALSE(Has(fit, "time_shift_suspected"));
  // The start's profile has its minimum next to the truth.
  ASSERT_EQ(fit.time_shift_profile_s.size(), 41u);
  const auto best = std::min_element(fit.time_shift_profile_rmse_nT.begin(),
                                     fit.time_shift_profile_rmse_nT.end()) -
                    fit.time_shift_profile_rmse_nT.begin();
  EXPECT_NEAR(fit.time_shift_profile_s[static_cast<std::size_t>(best)], 0.35, 0.1);
  const Eigen::VectorXd truth = pass.truth.Pack();
  for (int j = 0; j < truth.size(); ++j) {
    EXPECT_LT(std::abs(fit.model.Pack()[j] - truth[j]), 3 * fit.sigma[j]) << fit.parameter_names[j];
  }
}

TEST(TimeShift, NoLagIsNotFlaggedAndNeedsTimes) {
  const sim::SimulatedPass pass = sim::SimulatePass(TumblingPass());
  const FitResult plain = Calibrate(pass.data);
  EXPECT_FALSE(Has(plain, "time_shift_suspected"));
  FitOptions opt;
  opt.estimate_time_shift = true;
  const FitResult fit = Calibrate(pass.data, opt);
  EXPECT_LT(std::abs(fit.time_shift_s), 3 * fit.time_shift_sigma_s);
  Dataset no_times = pass.data;
  no_times.time_s.resize(0);
  EXPECT_THROW(Calibrate(no_times, opt), InputError);
  opt.level = ModelLevel::kConstant;
  EXPECT_THROW(Calibrate(pass.data, opt), InputError);
}

const Diagnostic* Find(const FitResult& fit, const std::string& code) {
  for (const Diagnostic& d : fit.diagnostics) {
    if (d.code == code) return &d;
  }
  return nullptr;
}

// The left-out-term scores are sums over the samples taken in one range per thread: on 2 or 3
// threads they flag the same terms with the same scores (to rounding) as on one.
TEST(TermDiagnostics, ScoresOnSeveralThreadsEqualOneThreads) {
  sim::PassConfig cfg = TumblingPass();
  cfg.time_shift_s = 0.35;
  cfg.temperature_swing_degC = 40.0;
  cfg.temperature_scale_per_degC = Eigen::Vector3d(200e-6, -200e-6, 150e-6);
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  ASSERT_GT(pass.data.size(), 2 * 4096);  // long enough for three ranges
  const FitResult one = Calibrate(pass.data);
  ASSERT_TRUE(one.summary.IsUsable());
  for (int threads : {2, 3}) {
    FitOptions opt;
    opt.num_threads = threads;
    const FitResult many = Calibrate(pass.data, opt);
    for (const char* code : {"time_shift_suspected", "temperature_scale_suspected"}) {
      const Diagnostic* a = Find(one, code);
      const Diagnostic* b = Find(many, code);
      ASSERT_NE(a, nullptr) << code;
      ASSERT_NE(b, nullptr) << code << " on " << threads << " threads";
      EXPECT_NEAR(b->value, a->value, 1e-9 * a->value) << code << " on " << threads << " threads";
    }
  }
}

TEST(TemperatureScale, RecoveredWithin3SigmaAndFlaggedWhenLeftOut) {
  sim::PassConfig cfg;
  cfg.temperature_swing_degC = 40.0;
  cfg.temperature_scale_per_degC = Eigen::Vector3d(200e-6, -200e-6, 150e-6);
  cfg.temperature_offset_nT_per_degC = Eigen::Vector3d(4.0, -3.0, 2.0);
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  ASSERT_EQ(pass.data.num_channels(), 5);
  const double floor = ExpectedFloor(pass);
  const FitResult plain = Calibrate(pass.data);
  ASSERT_TRUE(plain.summary.IsUsable());
  EXPECT_GT(plain.rmse_after_nT, 1.05 * floor);
  EXPECT_TRUE(Has(plain, "temperature_scale_suspected"));  // found by the channel's name
  FitOptions opt;
  opt.temperature_channel = "temp_degC";
  opt.estimate_temperature_scale = true;
  opt.temperature_reference_degC = cfg.temperature_mean_degC;
  const FitResult fit = Calibrate(pass.data, opt);
  ASSERT_TRUE(fit.summary.IsUsable()) << fit.summary.BriefReport();
  EXPECT_FALSE(Has(fit, "temperature_scale_suspected"));
  EXPECT_NEAR(fit.rmse_after_nT / floor, 1.0, 0.03);
  for (int a = 0; a < 3; ++a) {
    ASSERT_GT(fit.temperature_scale_sigma_per_degC[a], 0.0);
    EXPECT_LT(fit.temperature_scale_sigma_per_degC[a], 30e-6);
    EXPECT_LT(std::abs(fit.temperature_scale_per_degC[a] - cfg.temperature_scale_per_degC[a]),
              3 * fit.temperature_scale_sigma_per_degC[a])
        << a << ": " << fit.temperature_scale_per_degC[a];
  }
  const Eigen::VectorXd truth = pass.truth.Pack();
  for (int j = 0; j < truth.size(); ++j) {
    EXPECT_LT(std::abs(fit.model.Pack()[j] - truth[j]), 3 * fit.sigma[j]) << fit.parameter_names[j];
  }
  // θ₀ defaults to the mean of the channel.
  opt.temperature_reference_degC = std::numeric_limits<double>::quiet_NaN();
  const FitResult mean_ref = Calibrate(pass.data, opt);
  EXPECT_NEAR(mean_ref.temperature_reference_degC, pass.data.aux.row(4).mean(), 1e-9);
}

TEST(Terms, FixedTimeShiftAppliesAKnownLag) {
  sim::PassConfig cfg = TumblingPass();
  cfg.time_shift_s = 0.35;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions opt;
  opt.estimate_time_shift = true;
  opt.fixed.push_back(ParseFixedParameter("tau_s=0.35"));
  const FitResult fit = Calibrate(pass.data, opt);
  ASSERT_TRUE(fit.summary.IsUsable());
  EXPECT_EQ(fit.time_shift_s, 0.35);
  EXPECT_EQ(fit.time_shift_sigma_s, 0.0);
  EXPECT_TRUE(fit.time_shift_profile_s.empty());
  EXPECT_NEAR(fit.rmse_after_nT / ExpectedFloor(pass), 1.0, 0.03);
}

}  // namespace
}  // namespace magcal
