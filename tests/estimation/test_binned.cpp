// The binned fit: its block normal equations against finite differences of the residual, the
// block elimination against a dense solve, and the recovery of a drifting bias over 30 simulated
// days against the simulation truth (and against independent daily fits on held-out data).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "../../src/estimation/binned_problem.h"
#include "../../src/estimation/block_normal.h"
#include "magcal/core/error.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

using estimation_detail::AccumulateBinned;
using estimation_detail::BinnedProblem;
using estimation_detail::BinnedState;
using estimation_detail::BlockNormal;

/// Random directions with two smooth channels, three bins of 60 samples, bias and scales per bin.
struct Small {
  Dataset data;
  BinAssignment bins;
  BinnedFitOptions options;
};

Small MakeSmall() {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  Small s;
  const int n = 180;
  s.data.raw_nT.resize(3, n);
  s.data.aux.resize(2, n);
  s.data.ref_nT.resize(n);
  s.data.time_s.resize(n);
  s.data.aux_names = {"u0", "u1"};
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    s.data.raw_nT.col(i) = 40000.0 * dir + Eigen::Vector3d(300.0, -200.0, 100.0) * (1 + i / 60);
    s.data.aux(0, i) = 0.5 + 0.4 * std::sin(0.3 * i);
    s.data.aux(1, i) = 0.2 * std::cos(0.17 * i);
    s.data.ref_nT[i] = 39000.0 + 10.0 * g(rng);
    s.data.time_s[i] = 86400.0 * (i / 60) + 100.0 * (i % 60);
  }
  s.bins = AssignTimeBins(s.data.time_s, BinSpec::Parse("day"));
  s.options.fit.level = ModelLevel::kFull;
  s.options.per_bin = ParseParameterGroups("bias,scale");
  return s;
}

/// A state away from the optimum (so the residuals and the gradient are not small).
BinnedState SmallState(const BinnedProblem& pb) {
  BinnedState st;
  SensorModel m = SensorModel::Identity(pb.k);
  m.rho = 0.01;
  m.phi = -0.02;
  m.lambda = 0.015;
  m.s_nT_per_unit << 800, -300, 100, 200, 500, -700;
  st.shared_ext = Eigen::VectorXd::Zero(pb.np + 1);
  st.shared_ext.head(pb.np) = m.Pack();
  for (int j = 0; j < pb.num_bins(); ++j) {
    Eigen::VectorXd own(static_cast<Eigen::Index>(pb.local.size()));
    own << 1.01 + 0.01 * j, 0.98, 1.02 - 0.005 * j, 250.0 * (j + 1), -150.0 * j, 90.0;
    st.local.push_back(own);
  }
  return st;
}

/// The stacked residuals of every bin and their central-difference Jacobian over the stacked
/// parameters [shared, own of bin 0, own of bin 1, ...].
void NumericJacobian(const BinnedProblem& pb, const BinnedState& st, Eigen::VectorXd* r,
                     Eigen::MatrixXd* jac) {
  const int ps = static_cast<int>(pb.shared.size()), pl = static_cast<int>(pb.local.size());
  const int p = ps + pb.num_bins() * pl;
  auto residuals = [&](const BinnedState& s) {
    std::vector<double> out;
    for (int j = 0; j < pb.num_bins(); ++j) {
      const Eigen::VectorXd ext = s.BinExt(pb, j);
      const Eigen::VectorXd rj =
          MagnitudeResiduals(SensorModel::Unpack(ext.head(pb.np)), pb.bin_data[j]);
      out.insert(out.end(), rj.data(), rj.data() + rj.size());
    }
    return Eigen::VectorXd(Eigen::Map<Eigen::VectorXd>(out.data(), out.size()));
  };
  auto value = [&](BinnedState& s, int c) -> double& {
    if (c < ps) return s.shared_ext[pb.free[pb.shared[c]]];
    return s.local[(c - ps) / pl][(c - ps) % pl];
  };
  *r = residuals(st);
  jac->resize(r->size(), p);
  for (int c = 0; c < p; ++c) {
    BinnedState plus = st, minus = st;
    const double h = 1e-6 * std::max(1.0, std::abs(value(plus, c)));
    value(plus, c) += h;
    value(minus, c) -= h;
    jac->col(c) = (residuals(plus) - residuals(minus)) / (2 * h);
  }
}

TEST(BinnedFit, NormalEquationsMatchFiniteDifferences) {
  const Small s = MakeSmall();
  const BinnedProblem pb = estimation_detail::MakeBinnedProblem(s.data, s.bins, s.options);
  ASSERT_EQ(pb.num_bins(), 3);
  ASSERT_EQ(pb.local.size(), 6u);   // a, b, c, bias x, y, z
  ASSERT_EQ(pb.shared.size(), 9u);  // 3 angles, 6 S
  const BinnedState st = SmallState(pb);
  const BlockNormal ne = AccumulateBinned(pb, st, true);
  Eigen::VectorXd r;
  Eigen::MatrixXd j;
  NumericJacobian(pb, st, &r, &j);
  const Eigen::MatrixXd h_num = j.transpose() * j;
  const Eigen::VectorXd g_num = j.transpose() * r;
  EXPECT_NEAR(ne.cost, 0.5 * r.squaredNorm(), 1e-9 * ne.cost);
  const Eigen::MatrixXd h = ne.DenseMatrix();
  const Eigen::VectorXd g = ne.DenseGradient();
  ASSERT_EQ(h.rows(), 9 + 3 * 6);
  for (int a = 0; a < h.rows(); ++a) {
    EXPECT_NEAR(g[a], g_num[a], 1e-5 * (std::abs(g_num[a]) + std::sqrt(h_num(a, a) * ne.cost)));
    for (int b = 0; b < h.cols(); ++b) {
      const double tol = 1e-5 * std::sqrt(h_num(a, a) * h_num(b, b)) + 1e-12;
      EXPECT_NEAR(h(a, b), h_num(a, b), tol) << a << "," << b;
    }
  }
  // Bins do not couple: the dense matrix's off-diagonal bin blocks are zero.
  EXPECT_EQ(h.block(9, 15, 6, 6).norm(), 0.0);
}

TEST(BinnedFit, BlockEliminationEqualsDenseSolve) {
  const Small s = MakeSmall();
  const BinnedProblem pb = estimation_detail::MakeBinnedProblem(s.data, s.bins, s.options);
  const BlockNormal ne = AccumulateBinned(pb, SmallState(pb), true);
  const Eigen::MatrixXd h = ne.DenseMatrix();
  const Eigen::VectorXd g = ne.DenseGradient();
  for (double mu : {0.0, 1e-3}) {
    Eigen::MatrixXd damped = h;
    damped.diagonal() += mu * h.diagonal();
    const Eigen::VectorXd dense = damped.ldlt().solve(-g);
    Eigen::VectorXd ds;
    std::vector<Eigen::VectorXd> dl;
    ASSERT_TRUE(estimation_detail::SolveBlockNormal(ne, mu, &ds, &dl));
    Eigen::VectorXd stacked(dense.size());
    stacked << ds, dl[0], dl[1], dl[2];
    EXPECT_LT((stacked - dense).norm(), 1e-7 * dense.norm()) << "mu " << mu;
  }
  const estimation_detail::BlockCovariance cov = estimation_detail::InvertBlockNormal(ne, 2.0);
  ASSERT_TRUE(cov.ok);
  const Eigen::MatrixXd dense_cov = 2.0 * h.inverse();
  EXPECT_LT((cov.ss - dense_cov.topLeftCorner(9, 9)).norm(), 1e-7 * dense_cov.norm());
  for (int j = 0; j < 3; ++j) {
    EXPECT_LT((cov.ll[j] - dense_cov.block(9 + 6 * j, 9 + 6 * j, 6, 6)).norm(),
              1e-7 * dense_cov.norm());
    EXPECT_LT((cov.ls[j] - dense_cov.block(9 + 6 * j, 0, 6, 9)).norm(), 1e-7 * dense_cov.norm());
  }
}

/// 30 simulated days (0.02 Hz, tumbling RAX-like pass) whose bias drifts by `drift` nT/day.
sim::SimulatedPass ThirtyDays(const Eigen::Vector3d& drift) {
  sim::PassConfig cfg;
  cfg.seed = 11;
  cfg.duration_s = 30 * 86400.0;
  cfg.rate_hz = 0.02;
  cfg.field_model = "dipole";
  cfg.bias_drift_nT_per_day = drift;
  return sim::SimulatePass(cfg);
}

Dataset Subset(const Dataset& d, bool odd_hours) {
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const long long hour = static_cast<long long>(std::floor((d.time_s[i] - d.time_s[0]) / 3600));
    if ((hour % 2 == 1) == odd_hours) idx.push_back(i);
  }
  Dataset out;
  out.aux_names = d.aux_names;
  const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
  out.raw_nT.resize(3, m);
  out.aux.resize(d.num_channels(), m);
  out.ref_nT.resize(m);
  out.time_s.resize(m);
  for (Eigen::Index c = 0; c < m; ++c) {
    out.raw_nT.col(c) = d.raw_nT.col(idx[c]);
    out.aux.col(c) = d.aux.col(idx[c]);
    out.ref_nT[c] = d.ref_nT[idx[c]];
    out.time_s[c] = d.time_s[idx[c]];
  }
  return out;
}

double Rms(const Eigen::VectorXd& r) { return std::sqrt(r.squaredNorm() / r.size()); }

TEST(BinnedFit, ThirtyDaysOfDriftingBiasRecoveredAndBetterThanDailyFits) {
  const Eigen::Vector3d drift(5.0, -5.0, 5.0);
  const sim::SimulatedPass pass = ThirtyDays(drift);
  const Dataset train = Subset(pass.data, false), hold = Subset(pass.data, true);
  const BinAssignment bins = AssignTimeBins(train.time_s, BinSpec::Parse("day"));
  ASSERT_EQ(bins.num_bins(), 30);
  BinnedFitOptions opt;  // full level, bias per day, shape and S shared
  const BinnedFitResult fit = CalibrateBinned(train, bins, opt);
  ASSERT_TRUE(fit.fit.summary.IsUsable()) << fit.fit.summary.message;
  ASSERT_EQ(fit.bins.size(), 30u);

  // Each day's bias against the truth: the simulated bias averaged over the day's samples.
  double chi2 = 0.0, max_z = 0.0, mean_sigma = 0.0;
  for (int j = 0; j < 30; ++j) {
    const BinFit& b = fit.bins[j];
    double mean_days = 0.0;
    for (Eigen::Index i = 0; i < train.size(); ++i) {
      if (bins.bin_of[i] == j) mean_days += (train.time_s[i] - pass.data.time_s[0]) / 86400.0;
    }
    mean_days /= static_cast<double>(b.info.num_samples);
    const Eigen::Vector3d truth = pass.truth.bias_nT + drift * mean_days;
    for (int a = 0; a < 3; ++a) {
      const double sigma = b.sigma[param::kBiasX + a];
      ASSERT_GT(sigma, 0.0);
      const double z = (b.model.bias_nT[a] - truth[a]) / sigma;
      EXPECT_LT(std::abs(z), 3.0) << "day " << j << " axis " << a << " sigma " << sigma;
      chi2 += z * z;
      max_z = std::max(max_z, std::abs(z));
      mean_sigma += sigma / 90.0;
    }
  }
  std::printf("daily bias: chi2/90 = %.3f, max |z| = %.2f, mean 1-sigma %.2f nT\n", chi2 / 90.0,
              max_z, mean_sigma);
  EXPECT_GT(chi2 / 90.0, 0.5);  // the 1σ are neither far too large ...
  EXPECT_LT(chi2 / 90.0, 1.6);  // ... nor too small
  // The shared S against the truth, within 3σ.
  for (int j = param::kFirstS; j < NumParameters(4); ++j) {
    EXPECT_NEAR(fit.fit.model.Pack()[j], pass.truth.Pack()[j], 3 * fit.fit.sigma[j]) << j;
  }

  // Hold-out: the other hours of every day, under the day's model.
  std::vector<int> hold_bin(static_cast<std::size_t>(hold.size()));
  for (Eigen::Index i = 0; i < hold.size(); ++i) hold_bin[i] = FindTimeBin(bins, hold.time_s[i]);
  const double joint = Rms(BinnedResiduals(fit, hold, hold_bin));
  double ss = 0.0;
  FitOptions daily;
  for (int j = 0; j < 30; ++j) {
    Dataset day_train, day_hold;
    // Day j's samples of each set.
    auto pick = [&](const Dataset& d, const std::vector<int>& bin_of) {
      std::vector<int> in(bin_of.size());
      for (std::size_t i = 0; i < bin_of.size(); ++i) in[i] = bin_of[i] == j ? 0 : -1;
      BinAssignment a;
      a.bins = {BinInfo{}};
      a.bin_of = in;
      return estimation_detail::MakeBinnedProblem(d, a, opt).bin_data[0];
    };
    day_train = pick(train, bins.bin_of);
    day_hold = pick(hold, hold_bin);
    const FitResult f = Calibrate(day_train, daily);
    ASSERT_TRUE(f.summary.IsUsable()) << "day " << j;
    ss += MagnitudeResiduals(f.model, day_hold).squaredNorm();
  }
  const double independent = std::sqrt(ss / static_cast<double>(hold.size()));
  std::printf("hold-out RMSE: joint %.3f nT, independent daily fits %.3f nT (floor %.1f nT)\n",
              joint, independent, pass.noise_floor_nT);
  EXPECT_LT(joint, independent);
}

TEST(BinnedFit, RefusesTermsAndBinsWithTooFewSamples) {
  Small s = MakeSmall();
  BinnedFitOptions opt = s.options;
  opt.fit.estimate_time_shift = true;
  EXPECT_THROW(CalibrateBinned(s.data, s.bins, opt), InputError);
  opt = s.options;
  opt.min_samples_per_parameter = 20.0;  // 60 samples < 20 × 6 own parameters
  const BinnedFitResult r = CalibrateBinned(s.data, s.bins, opt);
  EXPECT_EQ(r.fit.summary.status, FitStatus::kRefused);
  opt = s.options;
  opt.fit.level = ModelLevel::kBias;
  opt.per_bin = ParseParameterGroups("scale");  // the bias level has no scale factors
  EXPECT_THROW(CalibrateBinned(s.data, s.bins, opt), InputError);
  BinAssignment wrong = s.bins;
  wrong.bin_of.pop_back();
  EXPECT_THROW(CalibrateBinned(s.data, wrong, s.options), InputError);
}

}  // namespace
}  // namespace magcal
