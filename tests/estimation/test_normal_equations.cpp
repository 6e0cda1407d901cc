// The vectorised block accumulation of the normal equations against a plain per-sample sum of
// MagnitudeResidual rows (whose Jacobian is checked against finite differences elsewhere).
#include <gtest/gtest.h>

#include <cmath>

#include "../../src/estimation/normal_equations.h"
#include "test_helpers.h"
#include "magcal/estimation/magnitude_residual.h"

namespace magcal {
namespace {

using estimation_detail::Accumulate;
using estimation_detail::EvaluateLoss;
using estimation_detail::Problem;

using testing_support::RandomData;
using testing_support::SomeModel;

void ExpectMatchesBruteForce(const Problem& pb, const SensorModel& m, double ref_nT) {
  const DatasetView& d = *pb.data;
  const int np = NumParameters(d.num_channels());
  const int p = static_cast<int>(pb.free.size());
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd jtr = Eigen::VectorXd::Zero(p);
  double cost = 0;
  Eigen::Index count = 0;
  const MagnitudeResidual res(m);
  Eigen::VectorXd jac(np + 1);
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (!pb.selection.Uses(i)) continue;
    const double ri = pb.unknown_reference ? ref_nT : d.ref_nT[i];
    const Eigen::Vector3d y = d.Raw(i);
    Eigen::VectorXd u(d.num_channels());
    d.Channels(i, u.data());
    const double r = res.Evaluate(y.data(), u.data(), ri, jac.data());
    jac[np] = -1.0;
    double rho, drho;
    EvaluateLoss(pb.loss, pb.loss_scale_nT, r * r, &rho, &drho);
    Eigen::VectorXd row(p);
    for (int j = 0; j < p; ++j) row[j] = jac[pb.free[static_cast<std::size_t>(j)]];
    jtj += drho * row * row.transpose();
    jtr += drho * r * row;
    cost += 0.5 * rho;
    ++count;
  }
  for (int threads : {1, 3}) {
    Problem q = pb;
    q.num_threads = threads;
    const auto ne = Accumulate(q, m, ref_nT, true);
    EXPECT_TRUE(ne.finite);
    EXPECT_EQ(ne.count, count);
    EXPECT_NEAR(ne.cost, cost, 1e-10 * cost);
    EXPECT_TRUE(ne.jtj.isApprox(jtj, 1e-10)) << threads;
    EXPECT_TRUE(ne.jtr.isApprox(jtr, 1e-10)) << threads;
    const auto cost_only = Accumulate(q, m, ref_nT, false);
    EXPECT_NEAR(cost_only.cost, cost, 1e-10 * cost);
  }
}

TEST(NormalEquations, BlockAccumulationEqualsPerSampleSum) {
  const Dataset d = RandomData(1000, 3);  // not a multiple of the block size
  const DatasetView view(d);
  Problem pb;
  pb.data = &view;
  for (int j = 0; j < NumParameters(3); ++j) pb.free.push_back(j);
  ExpectMatchesBruteForce(pb, SomeModel(3), 0.0);
}

TEST(NormalEquations, SubsetOfParametersRobustLossUnknownReferenceAndSelection) {
  const Dataset d = RandomData(777, 2);
  const DatasetView view(d);
  Problem pb;
  pb.data = &view;
  pb.free = {1, 2, 3, 4, 5, 6, 7, 8, 10, 14, NumParameters(2)};  // a fixed, R free
  pb.unknown_reference = true;
  pb.loss = LossFunction::kHuber;
  pb.loss_scale_nT = 5000.0;
  pb.selection.block_length = 100;
  pb.selection.parity = 1;
  ExpectMatchesBruteForce(pb, SomeModel(2), 30000.0);
  pb.loss = LossFunction::kCauchy;
  ExpectMatchesBruteForce(pb, SomeModel(2), 30000.0);
}

TEST(NormalEquations, LossFunctionsAgainstTheirDefinitions) {
  double rho, drho;
  EvaluateLoss(LossFunction::kHuber, 2.0, 9.0, &rho, &drho);  // |r| = 3 > 2
  EXPECT_DOUBLE_EQ(rho, 2 * 2.0 * 3.0 - 4.0);
  EXPECT_DOUBLE_EQ(drho, 2.0 / 3.0);
  EvaluateLoss(LossFunction::kHuber, 2.0, 1.0, &rho, &drho);
  EXPECT_DOUBLE_EQ(rho, 1.0);
  EXPECT_DOUBLE_EQ(drho, 1.0);
  EvaluateLoss(LossFunction::kCauchy, 2.0, 4.0, &rho, &drho);
  EXPECT_DOUBLE_EQ(rho, 4.0 * std::log(2.0));
  EXPECT_DOUBLE_EQ(drho, 0.5);
  // ρ' is the derivative of ρ(s): central difference.
  for (LossFunction l : {LossFunction::kHuber, LossFunction::kCauchy}) {
    for (double s : {0.5, 3.0, 30.0}) {
      double rp, rm, d0, unused;
      EvaluateLoss(l, 2.0, s, &unused, &d0);
      EvaluateLoss(l, 2.0, s + 1e-6, &rp, &unused);
      EvaluateLoss(l, 2.0, s - 1e-6, &rm, &unused);
      EXPECT_NEAR((rp - rm) / 2e-6, d0, 1e-6);
    }
  }
}

}  // namespace
}  // namespace magcal
