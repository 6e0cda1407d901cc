// The command line on data shaped like real users' files (common/realdata_gen.h): the right
// answer or a refusal with the reason, never a wrong answer with exit 0.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/cli_fixture.h"
#include "common/realdata_gen.h"
#include "common/run_cli.h"
#include "magcal/workflow/file/calibration_json.h"

namespace {

namespace fs = std::filesystem;
using magcal::testing::Csv;
using magcal::testing::Num;

using magcal::testing::Has;
using magcal::testing::Result;

class CliRealData : public magcal::testing::CliFixture {
 protected:
  // A drone log converted to CSV: boot microseconds, the field in µT, the current in mA, GPS
  // height in metres. Time zero (boot) is 123.456789 s before the first sample.
  void DroneCsv(const std::string& name, std::uint64_t seed) {
    magcal::testing::RigConfig c;
    c.seed = seed;
    c.samples = 1200;
    const magcal::testing::RigData d = magcal::testing::MakeRig(c, magcal::testing::DroneTruth());
    Write(name, Csv("TimeUS,MAG_X [uT],MAG_Y [uT],MAG_Z [uT],i_bat [mA],lat_deg,lon_deg,alt_m",
                    c.samples, [&](int i) {
                      return Num(123456789.0 + i * 1e5) + "," + Num(d.raw_nT(0, i) / 1000) + "," +
                             Num(d.raw_nT(1, i) / 1000) + "," + Num(d.raw_nT(2, i) / 1000) + "," +
                             Num(d.current_A(0, i) * 1000) + ",47.4,8.5,450";
                    }));
  }
  // The UTC of boot for DroneCsv: its first sample is at 2025-01-01T00:00:00Z.
  static std::string Boot() { return Num(1735689600.0 - 123.456789); }
};

TEST_F(CliRealData, DroneLogCalibratesAndTheCalibrationIsReused) {
  DroneCsv("day1.csv", 1);
  DroneCsv("day2.csv", 2);
  // Boot-relative microseconds without the UTC of boot: refused, naming the fix.
  Result r = Run("calibrate day1.csv --aux 'i_bat [mA]' --ref-model igrf -o cal.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "relative clock")) << r.err;
  EXPECT_FALSE(fs::exists(P("cal.json")));
  r = Run("calibrate day1.csv --aux 'i_bat [mA]' --ref-model igrf --time-offset " + Boot() +
          " -o cal.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "all (nT)")) << r.out;
  EXPECT_TRUE(Has(r.out, "cannot see a")) << r.out;
  EXPECT_TRUE(Has(r.out, "i_bat [mA] [mA]")) << r.out;
  const magcal::workflow::CalibrationFile cal =
      magcal::workflow::ReadCalibrationJson(P("cal.json"));
  EXPECT_EQ(cal.meta.channel_units, (std::vector<std::string>{"mA"}));
  EXPECT_EQ(cal.meta.position_units, "deg,m");
  EXPECT_EQ(cal.meta.time_unit, "us");
  EXPECT_NEAR(cal.Selected().model.a, 1.06, 3e-3);
  // validate reuses the columns, units, channels, model and positions; not the boot offset.
  r = Run("validate cal.json day2.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "relative clock")) << r.err;
  r = Run("validate cal.json day2.csv --time-offset " + Boot() + " --format csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "day2.csv")) << r.out;
  // PX4 compensation per kA from S per mA: COMP = -S(nT/A) * 1e-2; the truth's S_x is 35 nT/A.
  r = Run("export cal.json --format px4 --comp-channel 'i_bat [mA]' -o px4.params");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(P("px4.params"));
  std::string line;
  double xcomp = 0;
  while (std::getline(in, line)) {
    const auto at = line.find("CAL_MAG0_XCOMP\t");
    if (at != std::string::npos) xcomp = std::stod(line.substr(at + 15));
  }
  EXPECT_NEAR(xcomp, -0.35, 5e-3);
  EXPECT_TRUE(Has(r.err, "converted from nT/mA to nT/A")) << r.err;
  // A throttle compensation from a current: refused, nothing written.
  r =
      Run("export cal.json --format ardupilot --comp-channel 'i_bat [mA]' --comp-type throttle "
          "-o ap.params");
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(fs::exists(P("ap.params")));
  // apply --level constant needs no channel: a file without the current column works.
  Write("nocur.csv", "MAG_X [uT],MAG_Y [uT],MAG_Z [uT]\n30,-20,10\n");
  r = Run("calibrate day1.csv --aux 'i_bat [mA]' --ref-model igrf --level all --time-offset " +
          Boot() + " -o all.json");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("apply all.json nocur.csv --level constant");
  EXPECT_EQ(r.code, 0) << r.err;
  r = Run("apply all.json nocur.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "i_bat [mA]")) << r.err;
}

TEST_F(CliRealData, StaleAndMultiSatelliteTles) {
  const std::string iss = std::string(MAGCAL_TEST_DATA_DIR) + "/iss_2008.tle";
  std::ifstream t(iss);
  std::stringstream s;
  s << t.rdbuf();
  // Two satellites in one file (the second one a copy under another name and number).
  std::string two = s.str() + "OTHER\n" +
                    "1 99998U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2921\n" +
                    "2 99998  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563531\n";
  Write("two.tle", two);
  // 60 days after the epoch.
  Result r = Run("simulate --field igrf --tle '" + iss +
                 "' --start 2008-11-19T12:00:00Z --duration 1200 -o late.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("calibrate late.csv --aux i_px,i_nx,i_py,i_ny --ref-model igrf --tle '" + iss +
          "' -o c.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "days from the TLE epoch")) << r.err;
  EXPECT_TRUE(Has(r.err, "--tle-max-age")) << r.err;
  r = Run("calibrate late.csv --aux i_px,i_nx,i_py,i_ny --ref-model igrf --tle '" + iss +
          "' --tle-max-age 0 -o c.json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "days from the TLE epoch")) << r.err;  // still warned
  // At the epoch: a multi-satellite file needs --sat.
  r = Run("simulate --field igrf --tle '" + iss +
          "' --start 2008-09-20T12:00:00Z --duration 1200 -o near.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Run("calibrate near.csv --aux i_px,i_nx,i_py,i_ny --ref-model igrf --tle two.tle");
  EXPECT_EQ(r.code, 1) << r.err;
  r =
      Run("calibrate near.csv --aux i_px,i_nx,i_py,i_ny --ref-model igrf --tle two.tle --sat "
          "25544");
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(CliRealData, FieldToldDecimalYearsFromUnixSeconds) {
  Write("d.csv", "date,lat_deg,lon_deg,alt_km\n1900.0,0,0,0\n");
  Result r = Run("field d.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "\n1900.000000,")) << r.out;
  Write("a.csv", "date,lat_deg,lon_deg,alt_km\n123456,0,0,0\n");
  r = Run("field a.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "ambiguous")) << r.err;
}

}  // namespace
