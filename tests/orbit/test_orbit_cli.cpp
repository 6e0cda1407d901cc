// The `magcal orbit` command, run as a user runs it: positions against the SGP4 verification
// output, field columns, satellite selection and the exit codes of bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/run_cli.h"

namespace {

using Result = magcal::testing::CliResult;
using magcal::testing::RunCli;

std::string TempFile(const std::string& name, const std::string& text) {
  const std::string path =
      ::testing::TempDir() + "magcal_orbit_cli_" + std::to_string(::getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

const std::string kVanguard =
    "VANGUARD 1\n"
    "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753\n"
    "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667\n";
const std::string kDelta =
    "DELTA 1 DEB\n"
    "1 06251U 62025E   06176.82412014  .00008885  00000-0  12808-3 0  3985\n"
    "2 06251  58.0579  54.0425 0030035 139.1568 221.1854 15.56387291  6774\n";

// Header names -> column index, and the rows as text cells.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double At(std::size_t row, const std::string& name) const {
    return std::stod(rows.at(row).at(static_cast<std::size_t>(Col(name))));
  }
};

Csv Parse(const std::string& text) {
  Csv c;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (first) {
      c.header = cells;
      first = false;
    } else {
      c.rows.push_back(cells);
    }
  }
  return c;
}

TEST(OrbitCli, MatchesTheVerificationOutput) {
  // Vanguard 1 at 360 and 720 minutes after its epoch (2000-06-27T18:50:19.733568Z): tcppver.out
  // of Vallado et al. (2006) gives these TEME positions.
  const std::string tle = TempFile("vanguard.tle", kVanguard);
  const Result r = RunCli("orbit --tle '" + tle +
                          "' --start 2000-06-28T00:50:19.733568Z --end 2000-06-28T06:50:19.733568Z "
                          "--step 21600");
  ASSERT_EQ(r.status, 0) << r.out;
  const Csv c = Parse(r.out);
  ASSERT_EQ(c.rows.size(), 2u);
  const double expect[2][3] = {{-7154.03120202, -3783.17682504, -3536.19412294},
                               {-7134.59340119, 6531.68641334, 3260.27186483}};
  // Tolerance: the 6 decimals printed and the 0.2 us resolution of a Unix time at 7 km/s.
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(c.At(i, "x_teme_km"), expect[i][0], 1e-5);
    EXPECT_NEAR(c.At(i, "y_teme_km"), expect[i][1], 1e-5);
    EXPECT_NEAR(c.At(i, "z_teme_km"), expect[i][2], 1e-5);
    // ECEF differs from TEME by a rotation about z.
    EXPECT_NEAR(c.At(i, "z_ecef_km"), c.At(i, "z_teme_km"), 1e-6);
    EXPECT_NEAR(std::hypot(c.At(i, "x_ecef_km"), c.At(i, "y_ecef_km")),
                std::hypot(c.At(i, "x_teme_km"), c.At(i, "y_teme_km")), 1e-5);
    // The longitude is the ECEF azimuth.
    EXPECT_NEAR(c.At(i, "lon_deg"),
                std::atan2(c.At(i, "y_ecef_km"), c.At(i, "x_ecef_km")) * 180.0 / M_PI, 1e-6);
    // The field columns: F is the magnitude of the NED vector, and plausible at 2000-3700 km.
    const double f = std::sqrt(std::pow(c.At(i, "bn_nT"), 2) + std::pow(c.At(i, "be_nT"), 2) +
                               std::pow(c.At(i, "bd_nT"), 2));
    EXPECT_NEAR(c.At(i, "f_nT"), f, 2e-3);
    EXPECT_GT(f, 5000.0);
    EXPECT_LT(f, 40000.0);
  }
  EXPECT_EQ(c.rows[0][0], "2000-06-28T00:50:19.734Z");
}

TEST(OrbitCli, SelectsASatelliteFromAFileOfMany) {
  const std::string tle = TempFile("two.tle", kVanguard + kDelta);
  const Result none = RunCli("orbit --tle '" + tle + "' --step 600", true);
  EXPECT_EQ(none.status, 1);
  EXPECT_NE(none.out.find("choose one"), std::string::npos) << none.out;
  const Result by_number = RunCli("orbit --tle '" + tle + "' --sat 6251 --step 600 --model none");
  ASSERT_EQ(by_number.status, 0);
  const Csv c = Parse(by_number.out);
  EXPECT_EQ(c.header.back(), "alt_km");  // no field columns with --model none
  // Default span: one period (86400 / 15.56387291 s = 5551 s) from the epoch, 600 s steps.
  EXPECT_EQ(c.rows.size(), 10u);
  const double alt = c.At(0, "alt_km");
  EXPECT_GT(alt, 300.0);  // perigee 377 km (the verification set's comment)
  EXPECT_LT(alt, 450.0);
  const Result by_name = RunCli("orbit --tle '" + tle + "' --sat 'VANGUARD 1' --step 600");
  EXPECT_EQ(by_name.status, 0);
  EXPECT_EQ(RunCli("orbit --tle '" + tle + "' --sat ISS").status, 1);
}

TEST(OrbitCli, BadInputExitCodes) {
  std::string bad = kVanguard;
  bad[bad.find("4753") + 3] = '4';  // line 1's checksum digit
  const std::string tle = TempFile("bad.tle", bad);
  const Result r = RunCli("orbit --tle '" + tle + "'", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find(tle + ":2: column 69:"), std::string::npos) << r.out;

  const std::string good = TempFile("good.tle", kVanguard);
  EXPECT_EQ(RunCli("orbit --tle '" + good + "' --step 0").status, 2);
  EXPECT_EQ(RunCli("orbit --step 60").status, 2);  // --tle is required
  EXPECT_EQ(RunCli("orbit --tle '" + good + "' --start yesterday").status, 1);
  EXPECT_EQ(RunCli("orbit --tle /nonexistent.tle").status, 1);

  // A decaying object: the error names the time, and no output file is left behind.
  const std::string minotaur =
      TempFile("minotaur.tle",
               "1 28872U 05037B   05333.02012661  .25992681  00000-0  24476-3 0  1534\n"
               "2 28872  96.4736 157.9986 0303955 244.0492 110.6523 16.46015938 10708\n");
  const std::string out = ::testing::TempDir() + "magcal_orbit_cli_decay.csv";
  std::filesystem::remove(out);
  const Result d = RunCli("orbit --tle '" + minotaur + "' --step 600 -o '" + out + "'", true);
  EXPECT_EQ(d.status, 1);
  EXPECT_NE(d.out.find("decayed"), std::string::npos) << d.out;
  EXPECT_NE(d.out.find("2005-11-29T"), std::string::npos) << d.out;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
