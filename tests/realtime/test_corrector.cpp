// Corrector: agreement with SensorModel::Correct (an independent implementation: triangular solve
// of T rather than the precomputed A), round trip with SensorModel::Distort, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "magcal/core/error.h"
#include "magcal/realtime/corrector.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

TEST(Corrector, InvertsTheSimulatorsDistortion) {
  // The simulator's truth distorts the true field; the corrector must give it back.
  sim::PassConfig cfg;
  cfg.duration_s = 600;
  cfg.noise_nT = 0;
  cfg.quantization_nT = 0;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  const Corrector corrector(pass.truth, pass.data.aux_names);
  ASSERT_EQ(corrector.num_channels(), 4);
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    const Eigen::Vector3d raw = pass.data.raw_nT.col(i);
    const Eigen::VectorXd u = pass.data.aux.col(i);
    const Eigen::Vector3d out = corrector.Correct(raw, u);
    // Relative agreement at rounding level of a ~40 µT field.
    EXPECT_LT((out - pass.b_sensor_nT.col(i)).norm(), 1e-8) << "sample " << i;
  }
}

TEST(Corrector, AgreesWithSensorModelCorrect) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  SensorModel m = sim::PassConfig::DefaultTruth();
  const Corrector corrector(m);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d raw(30000 * n(rng), 30000 * n(rng), 30000 * n(rng));
    const Eigen::Vector4d u(n(rng), n(rng), n(rng), n(rng));
    const Eigen::Vector3d expected = m.Correct(raw, u);
    const Eigen::Vector3d got = corrector.Correct(raw, u);
    EXPECT_LT((got - expected).norm(), 1e-10 * (1 + expected.norm()));
  }
}

TEST(Corrector, AliasingInputAndOutputIsAllowed) {
  const SensorModel m = sim::PassConfig::DefaultTruth();
  const Corrector corrector(m);
  const double u[4] = {0.1, 0.2, 0.0, 0.4};
  double raw[3] = {21000.0, -13000.0, 37000.0};
  double out[3];
  corrector.Correct(raw, u, out);
  corrector.Correct(raw, u, raw);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(raw[i], out[i]);
}

TEST(Corrector, PrecomputedMatrixIsTheInverseOfT) {
  const SensorModel m = sim::PassConfig::DefaultTruth();
  const Corrector corrector(m);
  const Eigen::Matrix3d prod = corrector.correction_matrix() * m.ScaleSkew();
  EXPECT_LT((prod - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_EQ(corrector.correction_matrix()(0, 1), 0.0);
  EXPECT_EQ(corrector.correction_matrix()(0, 2), 0.0);
  EXPECT_EQ(corrector.correction_matrix()(1, 2), 0.0);
}

TEST(Corrector, ChannelNamesAndCounts) {
  const SensorModel m = sim::PassConfig::DefaultTruth();
  const Corrector corrector(m, {"i_px", "i_nx", "i_py", "i_ny"});
  EXPECT_EQ(corrector.ChannelIndex("i_py"), 2);
  EXPECT_EQ(corrector.ChannelIndex("nope"), -1);
  EXPECT_THROW(Corrector(m, {"only_one"}), InputError);
  EXPECT_THROW(corrector.Correct(Eigen::Vector3d(1, 2, 3), Eigen::VectorXd(3)), InputError);
}

TEST(Corrector, RefusesInvalidModels) {
  SensorModel m = SensorModel::Identity(0);
  m.a = -1.0;
  EXPECT_THROW(Corrector{m}, InputError);
  SensorModel many = SensorModel::Identity(Corrector::kMaxChannels + 1);
  EXPECT_THROW(Corrector{many}, InputError);
  SensorModel nan = SensorModel::Identity(1);
  nan.bias_nT.x() = std::nan("");
  EXPECT_THROW(Corrector{nan}, InputError);
}

}  // namespace
}  // namespace magcal
