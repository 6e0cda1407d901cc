#include <gtest/gtest.h>

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/geo/wgs84.h"
#include "magcal/sim/simulator.h"

namespace magcal::sim {
namespace {

TEST(Simulator, RaxLikePassHasTheAdvertisedShape) {
  const PassConfig config;
  const SimulatedPass pass = SimulatePass(config);
  const Eigen::Index n = pass.data.size();
  ASSERT_EQ(n, 9000);
  EXPECT_NO_THROW(pass.data.Validate());
  // IGRF magnitude along a 650–720 km orbit: about 20–50 µT, dipping to about 18 µT over the
  // South Atlantic Anomaly.
  EXPECT_GT(pass.data.ref_nT.minCoeff(), 16000.0);
  EXPECT_LT(pass.data.ref_nT.maxCoeff(), 52000.0);
  EXPECT_GT(pass.data.ref_nT.maxCoeff() - pass.data.ref_nT.minCoeff(), 20000.0);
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

TEST(Simulator, DefaultOrbitIsTheRaxLikeTleAndFieldIsIgrf) {
  PassConfig config;
  config.duration_s = 6000;
  const SimulatedPass pass = SimulatePass(config);
  double min_h = 1e9, max_h = 0, max_lat = 0;
  for (Eigen::Index i = 0; i < pass.data.size(); ++i) {
    const geo::Geodetic g = geo::EcefToGeodetic(pass.r_ecef_km.col(i));
    min_h = std::min(min_h, g.height_km);
    max_h = std::max(max_h, g.height_km);
    max_lat = std::max(max_lat, std::abs(g.lat_rad));
  }
  EXPECT_GT(min_h, 600.0);
  EXPECT_LT(max_h, 780.0);
  EXPECT_NEAR(max_lat * 180.0 / 3.14159265358979, 72.0, 0.5);  // reaches the inclination
  // The reference is IGRF-14 at the position and time, independently evaluated here.
  const field::MagneticModel igrf = field::MagneticModel::Builtin("igrf14");
  for (Eigen::Index i : {Eigen::Index(0), Eigen::Index(2500), Eigen::Index(5999)}) {
    const double year = DecimalYearFromUnix(pass.data.time_s[i]);
    EXPECT_NEAR(igrf.FieldEcef(year, pass.r_ecef_km.col(i)).norm(), pass.data.ref_nT[i], 1e-6);
  }
}

TEST(Simulator, CircularOrbitAndDipoleRemainAvailable) {
  PassConfig config;
  config.tle_line1.clear();
  config.tle_line2.clear();
  config.field_model = "dipole";
  config.duration_s = 3000;
  const SimulatedPass pass = SimulatePass(config);
  for (Eigen::Index i = 0; i < pass.data.size(); i += 500) {
    EXPECT_NEAR(pass.r_ecef_km.col(i).norm(), 6378.137 + config.altitude_km, 1e-6);
  }
  EXPECT_GT(pass.data.ref_nT.minCoeff(), 20000.0);
  EXPECT_LT(pass.data.ref_nT.maxCoeff(), 50000.0);
}

TEST(Simulator, BadTleIsRefused) {
  PassConfig config;
  config.tle_line1[68] = config.tle_line1[68] == '0' ? '1' : '0';  // break the checksum
  EXPECT_THROW(SimulatePass(config), InputError);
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
