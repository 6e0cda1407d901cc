// Adversarial input through the command line: nothing crashes, hangs, reads without bound or
// loses a file. Every case here once crashed, hung or lost data; each must end in exit 1 (or 0)
// with a reason, never a signal (the runner reports a signal as -1).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/cli_fixture.h"

namespace {

namespace fs = std::filesystem;

using magcal::testing::Has;
using magcal::testing::ReadAll;
using magcal::testing::Result;

class Robust : public magcal::testing::CliFixture {
 protected:
  Robust() : CliFixture(magcal::testing::WorkDir::kSubdirectory) {}
  /// A short simulated pass and its calibration (cal.json), made once per test that needs it.
  void MakeCalibration() {
    ASSERT_EQ(Run("simulate --duration 1200 -o pass.csv").code, 0);
    const Result r =
        Run("calibrate pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT -o cal.json");
    ASSERT_EQ(r.code, 0) << r.err;
  }
};

// A calibration JSON nested 10^4..2x10^5 levels deep overflowed the stack of every command that
// reads one.
TEST_F(Robust, DeeplyNestedCalibrationJsonIsRefusedByEveryReader) {
  Write("d.csv", "bx,by,bz\n1,2,3\n");
  for (std::size_t depth : {10000u, 200000u}) {
    Write("deep.json", "{\"schema\":" + std::string(depth, '[') + std::string(depth, ']') + "}");
    for (const std::string cmd :
         {"apply deep.json d.csv", "validate deep.json d.csv", "export deep.json",
          "report deep.json d.csv -o rep", "track d.csv --ref-constant 48500 --prior deep.json"}) {
      const Result r = Run(cmd);
      EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
      EXPECT_TRUE(Has(r.err, "deep.json:1: column 74: JSON nested deeper than the limit of 64"))
          << cmd << ": " << r.err;
    }
  }
}

// Endless input (/dev/zero) was read until memory ran out; now each reader stops at its limit.
TEST_F(Robust, EndlessInputIsRefusedAtTheReadersLimit) {
  Write("d.csv", "bx,by,bz\n1,2,3\n");
  const struct {
    std::string args, limit, stdin_file;
  } cases[] = {
      {"apply /dev/zero d.csv", "limit of 16 MiB", ""},
      {"export -", "limit of 16 MiB", "/dev/zero"},
      {"simulate --config /dev/zero -o p.csv", "limit of 16 MiB", ""},
      {"orbit --tle /dev/zero", "limit of 64 MiB", ""},
      {"field --model /dev/zero --lat 10 --lon 20 --date 2025-01-01", "limit of 16 MiB", ""},
  };
  for (const auto& c : cases) {
    const Result r = Run(c.args, c.stdin_file);
    EXPECT_EQ(r.code, 1) << c.args << ": " << r.err;
    EXPECT_TRUE(Has(r.err, c.limit)) << c.args << ": " << r.err;
    EXPECT_LT(r.err.size(), 1000u) << c.args;
  }
  EXPECT_FALSE(fs::exists(P("p.csv")));
}

// A FIFO as the calibration file: read once, in one pass (it used to be opened twice).
TEST_F(Robust, CalibrationFromAFifoIsReadOnce) {
  MakeCalibration();
  const Result want = Run("export cal.json");
  ASSERT_EQ(want.code, 0) << want.err;
  ASSERT_EQ(::mkfifo(P("cal.fifo").c_str(), 0600), 0);
  // magcal reads the FIFO in the background while cat fills it; the exit status is magcal's.
  const Result got = Run("export cal.fifo -o fifo.out 2> fifo.err & cat '" + P("cal.json") +
                         "' > '" + P("cal.fifo") + "'; wait $!");
  EXPECT_EQ(got.code, 0) << ReadAll(P("fifo.err"));
  std::string out = ReadAll(P("fifo.out"));
  const std::size_t at = out.find("\"cal.fifo\"");  // the source it names
  ASSERT_NE(at, std::string::npos) << out;
  out.replace(at, 10, "\"cal.json\"");
  EXPECT_EQ(out, want.out);
}

// A JSON number too large for a double: the file and the place are named.
TEST_F(Robust, JsonNumberOverflowNamesTheFileAndLine) {
  Write("cfg.json", "{\n  \"duration_s\": 1e400\n}\n");
  const Result r = Run("simulate --config cfg.json -o p.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "cfg.json:2: column 17: malformed JSON: number overflow")) << r.err;
  EXPECT_FALSE(fs::exists(P("p.csv")));
}

// Sizes that cannot fit in memory are refused up front with the limit (not std::bad_alloc).
TEST_F(Robust, HugeSizesAreRefusedUpFrontWithTheLimit) {
  Result r = Run("simulate --duration 1e9 --rate 1 -o p.csv");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(Has(r.err, "more than the limit of 20000000")) << r.err;
  Write("iss.tle",
        "ISS (ZARYA)\n"
        "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
        "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n");
  r = Run("orbit --tle iss.tle --start 2008-09-20T00:00:00Z --end 2010-01-01T00:00:00Z --step 1");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(Has(r.err, "more than the limit of 5000000")) << r.err;
  EXPECT_FALSE(Has(r.err, "bad_alloc")) << r.err;
  // Settings whose output the readers would refuse: no sample, duplicate or unusable names.
  for (const std::string flags : {"--duration 0.5", "--channels a,a,b,c", "--channels 'a b,c,d,e'",
                                  "--inclination-deg nan", "--start 1e15"}) {
    r = Run("simulate " + flags + " -o p.csv");
    EXPECT_TRUE(r.code == 1 || r.code == 2) << flags << ": " << r.code << " " << r.err;
    EXPECT_FALSE(r.err.empty()) << flags;
  }
  EXPECT_FALSE(fs::exists(P("p.csv")));
}

// No command writes over one of its own inputs, under any name, and two outputs never collide.
TEST_F(Robust, NoCommandWritesOverItsInputs) {
  MakeCalibration();
  const std::string cal = ReadAll(P("cal.json")), pass = ReadAll(P("pass.csv"));
  ASSERT_EQ(::link(P("pass.csv").c_str(), P("hard.csv").c_str()), 0);
  ASSERT_EQ(::symlink("cal.json", P("soft.json").c_str()), 0);
  for (const std::string cmd :
       {"simulate --truth x.json -o x.json", "simulate --config cfg.json -o cfg.json",
        "apply cal.json pass.csv -o ./pass.csv", "apply cal.json pass.csv -o hard.csv",
        "apply cal.json pass.csv -o soft.json", "export cal.json -o ../work/cal.json",
        "calibrate pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT -o hard.csv",
        "validate cal.json pass.csv -o pass.csv", "track pass.csv --ref-column bref_nT -o pass.csv",
        "field --model igrf pass.csv -o pass.csv"}) {
    Write("cfg.json", "{}");
    const Result r = Run(cmd);
    EXPECT_EQ(r.code, 1) << cmd << ": " << r.err;
    EXPECT_TRUE(Has(r.err, "also an input") || Has(r.err, "two outputs are the same file"))
        << cmd << ": " << r.err;
    EXPECT_FALSE(fs::exists(P("x.json"))) << cmd;
  }
  EXPECT_EQ(ReadAll(P("cal.json")), cal);
  EXPECT_EQ(ReadAll(P("pass.csv")), pass);
  EXPECT_EQ(ReadAll(P("cfg.json")), "{}");
}

// report -o DIR: no parents created, existing reports kept without --force, nothing left behind
// when it fails.
TEST_F(Robust, ReportDirectoryIsNeverClobberedOrLeftHalfWritten) {
  MakeCalibration();
  Result r = Run("report cal.json pass.csv -o missing/rep --no-svg");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(Has(r.err, "does not exist")) << r.err;
  EXPECT_FALSE(fs::exists(P("missing")));
  fs::create_directory(P("rep"));
  Write("rep/summary.md", "my notes");
  r = Run("report cal.json pass.csv -o rep --no-svg");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(Has(r.err, "--force")) << r.err;
  EXPECT_EQ(ReadAll(P("rep/summary.md")), "my notes");
  // A data set that fails to load after the calibration was read: no directory, no stray files.
  Write("bad.csv", "bx,by\n1,2\n");
  r = Run("report cal.json pass.csv bad.csv -o new --no-svg");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(fs::exists(P("new")));
  r = Run("report cal.json pass.csv -o rep --no-svg --force");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(ReadAll(P("rep/summary.md")), "my notes");
  for (const auto& e : fs::directory_iterator(work_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

// A full disk (/dev/full) or a missing directory: exit 1 with the reason, no partial file.
TEST_F(Robust, WriteFaultsFailCleanlyForEveryCommand) {
  MakeCalibration();
  Write("iss.tle",
        "1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927\n"
        "2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537\n");
  const std::string commands[] = {
      "simulate --duration 100 --truth t.json",
      "calibrate pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT",
      "apply cal.json pass.csv",
      "validate cal.json pass.csv",
      "export cal.json",
      "export cal.json --format c-header",
      "track pass.csv --ref-column bref_nT",
      "field --model igrf --lat 10 --lon 20 --date 2025-01-01",
      "orbit --tle iss.tle",
      "simulate --duration 100 --print-config",
  };
  const auto before = ReadAll(P("cal.json"));
  for (const std::string& c : commands) {
    Result r = Run(c + " -o /dev/full");
    EXPECT_EQ(r.code, 1) << c << ": " << r.err;
    EXPECT_TRUE(Has(r.err, "No space left on device")) << c << ": " << r.err;
    r = Run(c + " -o nowhere/out.txt");
    EXPECT_EQ(r.code, 1) << c << ": " << r.err;
    EXPECT_TRUE(Has(r.err, "nowhere/out.txt")) << c << ": " << r.err;
    EXPECT_TRUE(Has(r.err, "No such file or directory")) << c << ": " << r.err;
  }
  // Several files: all or none (the CSV does not appear when its truth file cannot be written).
  Result r = Run("simulate --duration 100 -o two.csv --truth /dev/full");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(fs::exists(P("two.csv")));
  r = Run("demo -o /dev/full");
  EXPECT_EQ(r.code, 1) << r.err;
  r = Run("report cal.json pass.csv -o /dev/full");
  EXPECT_EQ(r.code, 1) << r.err;
  r = Run("demo -o nowhere/demo");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(ReadAll(P("cal.json")), before);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(work_)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"cal.json", "iss.tle", "pass.csv", "pass.truth.json"}));
}

}  // namespace
