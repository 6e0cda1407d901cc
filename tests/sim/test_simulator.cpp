#include <gtest/gtest.h>

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/sim/simulator.h"

namespace magcal::sim {
namespace {

TEST(Simulator, RaxLikePassHasTheAdvertisedShape) {
  const PassConfig config;
  const SimulatedPass pass = SimulatePass(config);
  const Eigen::Index n = pass.data.size();
  ASSERT_EQ(n, 9000);
  EXPECT_NO_THROW(pass.data.Validate());
  // Field magnitude of a 650 km orbit: about 20–50 µT.
  EXPECT_GT(pass.data.ref_nT.minCoeff(), 20000.0);
  EXPECT_LT(pass.data.ref_nT.maxCoeff(), 50000.0);
  // Currents within 0–0.5 A (plus noise), and an eclipse with all panels dark.
  EXPECT_GE(pass.data.aux.minCoeff(), 0.0);
  EXPECT_LT(pass.data.aux.maxCoeff(), 0.52);
  int eclipsed = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (pass.in_eclipse[i]) {
      ++eclipsed;
      EXPECT_LT(pass.data.aux.col(i).maxCoeff(), 0.02);
    }
  }
  EXPECT_GT(eclipsed, 1000);
  EXPECT_LT(eclipsed, n / 2);
}

TEST(Simulator, RawEqualsTruthModelPlusNoiseAtTheNoiseFloor) {
  PassConfig config;
  const SimulatedPass pass = SimulatePass(config);
  double sum2 = 0;
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    const Eigen::Vector3d model =
        pass.truth.Distort(pass.b_sensor_nT.col(i), pass.data.aux.col(i));
    sum2 += (pass.data.raw_nT.col(i) - model).squaredNorm();
  }
  const double rms_per_axis = std::sqrt(sum2 / (3.0 * pass.data.size()));
  EXPECT_NEAR(rms_per_axis, pass.noise_floor_nT, 0.03 * pass.noise_floor_nT);
  // |B| in the body frame is the reference magnitude (rotation preserves it).
  EXPECT_NEAR(pass.b_sensor_nT.col(17).norm(), pass.data.ref_nT[17], 1e-6);
}

TEST(Simulator, SeedsAreReproducibleAndDistinct) {
  PassConfig a;
  a.duration_s = 100;
  PassConfig b = a;
  b.seed = 2;
  EXPECT_EQ(SimulatePass(a).data.raw_nT, SimulatePass(a).data.raw_nT);
  EXPECT_NE(SimulatePass(a).data.raw_nT, SimulatePass(b).data.raw_nT);
}

TEST(Simulator, AttitudeCoversManyDirections) {
  const SimulatedPass pass = SimulatePass(PassConfig{});
  // Mean of the unit field directions in the body frame is small for a tumbling spacecraft.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) mean += pass.b_sensor_nT.col(i).normalized();
  mean /= static_cast<double>(pass.data.size());
  EXPECT_LT(mean.norm(), 0.3);
}

TEST(Simulator, InvalidConfigIsRefused) {
  PassConfig c;
  c.rate_hz = 0;
  EXPECT_THROW(SimulatePass(c), InputError);
  c = PassConfig{};
  c.channel_names.pop_back();
  EXPECT_THROW(SimulatePass(c), InputError);
}

}  // namespace
}  // namespace magcal::sim
