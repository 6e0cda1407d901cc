// The `magcal field` command, run as a user runs it: published values through the flags and
// through a CSV on stdin, and the exit codes of bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/run_cli.h"

namespace {

using Result = magcal::testing::CliResult;
using magcal::testing::RunCli;

// The data rows of the output CSV, split into numbers; checks the header names x_nT etc.
std::vector<std::vector<double>> Rows(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("year,lat_deg,lon_deg,", 0), 0u) << line;
  EXPECT_NE(line.find(",x_nT,y_nT,z_nT,f_nT,h_nT,d_deg,i_deg,"), std::string::npos) << line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

TEST(FieldCli, BgsIgrf14PointFromFlags) {
  // BGS IGRF-14 test point: 2010.0, colatitude 170 deg, longitude 0, r = 6371 km (geocentric):
  // X = 17529.48, Y = -7143.78, Z = -42722.46 nT. BGS truncates to 0.01 nT (an independent
  // mpmath evaluation gives 17529.48994), and the CLI rounds to 0.001 nT: hence 0.01 + 0.0005.
  constexpr double kTol = 0.01 + 0.0005;
  const Result r =
      RunCli("field --model igrf --date 2010 --geocentric --lat -80 --lon 0 --radius-km 6371");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto rows = Rows(r.out);
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_GE(rows[0].size(), 7u);
  EXPECT_NEAR(rows[0][4], 17529.48, kTol);
  EXPECT_NEAR(rows[0][5], -7143.78, kTol);
  EXPECT_NEAR(rows[0][6], -42722.46, kTol);
}

TEST(FieldCli, Wmm2025PointsFromFlagsAndFromStdin) {
  // WMM2025 Technical Report table: 2025.0, h 0, lat 80, lon 0: X 6521.6 Y 145.9 Z 54791.5,
  // D 1.28 deg, I 83.21 deg; 2027.5, h 100 km, lat -80, lon 240: X 5984.0 Y 14760.1 Z -49317.7.
  const Result a = RunCli("field --model wmm --date 2025-01-01 --lat 80 --lon 0 --alt-km 0");
  ASSERT_EQ(a.status, 0) << a.out;
  const auto ra = Rows(a.out);
  ASSERT_EQ(ra.size(), 1u);
  EXPECT_NEAR(ra[0][4], 6521.6, 0.06);
  EXPECT_NEAR(ra[0][5], 145.9, 0.06);
  EXPECT_NEAR(ra[0][6], 54791.5, 0.06);
  EXPECT_NEAR(ra[0][9], 1.28, 0.006);
  EXPECT_NEAR(ra[0][10], 83.21, 0.006);
  const Result b = RunCli("field --model wmm", false,
                          "year,lat_deg,lon_deg,alt_km\n2027.5,-80,240,100\n2025.0,0,120,0\n");
  ASSERT_EQ(b.status, 0) << b.out;
  const auto rb = Rows(b.out);
  ASSERT_EQ(rb.size(), 2u);
  EXPECT_NEAR(rb[0][4], 5984.0, 0.06);
  EXPECT_NEAR(rb[0][5], 14760.1, 0.06);
  EXPECT_NEAR(rb[0][6], -49317.7, 0.06);
  EXPECT_NEAR(rb[1][4], 39677.8, 0.06);
}

TEST(FieldCli, ErrorsAndExitCodes) {
  // Impossible latitude: a data error, exit 1, the message says why.
  const Result lat = RunCli("field --date 2020 --lat 91 --lon 0", true);
  EXPECT_EQ(lat.status, 1) << lat.out;
  EXPECT_NE(lat.out.find("latitude"), std::string::npos) << lat.out;
  // A malformed CSV cell: exit 1, naming <stdin>, the line and the column.
  const Result cell =
      RunCli("field", true, "year,lat_deg,lon_deg,alt_km\n2020,1,2,3\n2020,x,2,3\n");
  EXPECT_EQ(cell.status, 1) << cell.out;
  EXPECT_NE(cell.out.find("<stdin>:3"), std::string::npos) << cell.out;
  EXPECT_NE(cell.out.find("lat_deg"), std::string::npos) << cell.out;
  // A missing coefficient file: exit 1.
  EXPECT_EQ(RunCli("field --model /nonexistent/IGRF15.shc --date 2020 --lat 0 --lon 0").status, 1);
  // Usage errors: exit 2.
  EXPECT_EQ(RunCli("field --date 2020 --lat 0 --lon 0 --no-such-flag").status, 2);
  EXPECT_EQ(RunCli("field --date 2020 --lat 0").status, 2);
  // Outside the validity: a warning by default, an error with --strict.
  const Result warn = RunCli("field --model wmm --date 2031 --lat 0 --lon 0", true);
  EXPECT_EQ(warn.status, 0) << warn.out;
  EXPECT_NE(warn.out.find("warning"), std::string::npos) << warn.out;
  EXPECT_EQ(RunCli("field --model wmm --date 2031 --lat 0 --lon 0 --strict").status, 1);
}

}  // namespace
