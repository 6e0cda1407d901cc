// The published test values of the WMM2025 Technical Report and of the BGS IGRF-14 test points,
// read from tests/field/data/published_values.txt (copied there with their sources named).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "magcal/field/magnetic_model.h"

namespace magcal::field {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Rows of the numeric table in a [section] of the data file.
std::vector<std::vector<double>> Section(const std::string& name) {
  std::ifstream in(std::string(MAGCAL_TEST_DATA_DIR) + "/published_values.txt");
  EXPECT_TRUE(in.good());
  std::vector<std::vector<double>> rows;
  std::string line, current;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      current = line.substr(1, line.find(']') - 1);
      continue;
    }
    if (current != name) continue;
    std::istringstream ss(line);
    std::vector<double> row;
    std::string tok;
    while (ss >> tok) row.push_back(tok == "NaN" ? std::nan("") : std::stod(tok));
    rows.push_back(row);
  }
  return rows;
}

TEST(PublishedValues, Wmm2025TechnicalReportTable) {
  const auto rows = Section("wmm2025");
  ASSERT_EQ(rows.size(), 12u);
  const MagneticModel wmm = MagneticModel::Builtin("wmm2025");
  constexpr double kTolNt = 0.06, kTolDeg = 0.006;
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 19u);
    const geo::Geodetic p{r[2] * kDeg, r[3] * kDeg, r[1]};
    const FieldElements e = wmm.Evaluate(r[0], p);
    SCOPED_TRACE(testing::Message() << "year " << r[0] << " h " << r[1] << " lat " << r[2]);
    EXPECT_NEAR(e.x_nT, r[4], kTolNt);
    EXPECT_NEAR(e.y_nT, r[5], kTolNt);
    EXPECT_NEAR(e.z_nT, r[6], kTolNt);
    EXPECT_NEAR(e.h_nT, r[7], kTolNt);
    EXPECT_NEAR(e.f_nT, r[8], kTolNt);
    EXPECT_NEAR(e.inclination_rad / kDeg, r[9], kTolDeg);
    EXPECT_NEAR(e.declination_rad / kDeg, r[10], kTolDeg);
    const double gv = GridVariation_rad(p.lat_rad, p.lon_rad, e.declination_rad);
    if (std::isnan(r[11])) {
      EXPECT_TRUE(std::isnan(gv));
    } else {
      EXPECT_NEAR(gv / kDeg, r[11], kTolDeg);
    }
    EXPECT_NEAR(e.xdot_nT_per_yr, r[12], kTolNt);
    EXPECT_NEAR(e.ydot_nT_per_yr, r[13], kTolNt);
    EXPECT_NEAR(e.zdot_nT_per_yr, r[14], kTolNt);
    EXPECT_NEAR(e.hdot_nT_per_yr, r[15], kTolNt);
    EXPECT_NEAR(e.fdot_nT_per_yr, r[16], kTolNt);
    EXPECT_NEAR(e.inclination_dot_rad_per_yr / kDeg, r[17], kTolDeg);
    EXPECT_NEAR(e.declination_dot_rad_per_yr / kDeg, r[18], kTolDeg);
  }
}

TEST(PublishedValues, Igrf14BgsGeocentricPoints) {
  const auto rows = Section("igrf14");
  ASSERT_EQ(rows.size(), 12u);
  const MagneticModel igrf = MagneticModel::Builtin("igrf14");
  for (const auto& r : rows) {
    ASSERT_EQ(r.size(), 7u);
    const geo::GeocentricSpherical p{r[3], (90.0 - r[1]) * kDeg, r[2] * kDeg};
    const FieldElements e = igrf.EvaluateGeocentric(r[0], p);
    SCOPED_TRACE(testing::Message() << "year " << r[0] << " colat " << r[1]);
    // BGS's figures are truncated (not rounded) to 0.01 nT: e.g. 2010 X = 17529.48 where an
    // independent arbitrary-precision evaluation gives 17529.48994. Hence within 0.01 nT.
    EXPECT_NEAR(e.x_nT, r[4], 0.01);
    EXPECT_NEAR(e.y_nT, r[5], 0.01);
    EXPECT_NEAR(e.z_nT, r[6], 0.01);
  }
}

}  // namespace
}  // namespace magcal::field
