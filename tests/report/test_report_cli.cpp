// `magcal report` end to end: simulate, calibrate, report; exit codes and files.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "common/run_cli.h"
#include "magcal/report/image_stats.h"
#include "report_test_util.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;

// The standard output and error of the last RunCli.
std::string last_out, last_err;

// Runs the CLI with `args` in `dir` (tests/common/run_cli.h). Returns the exit code.
int RunCli(const fs::path& dir, const std::string& args) {
  magcal::testing::CliOptions o;
  o.workdir = dir.string();
  const magcal::testing::CliResult r = magcal::testing::RunCli(args, o);
  last_out = r.out;
  last_err = r.err;
  return r.status;
}

class ReportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(testing::TempDir("cli"));
    ASSERT_EQ(RunCli(*dir_, "simulate --duration 3000 -o pass1.csv"), 0);
    ASSERT_EQ(
        RunCli(*dir_, "simulate --duration 3000 --seed 2 --body-rate-deg-s -3 2.5 1 -o pass2.csv"),
        0);
    ASSERT_EQ(
        RunCli(*dir_,
               "calibrate pass1.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --level all "
               "-o cal.json"),
        0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static fs::path* dir_;
};
fs::path* ReportCli::dir_ = nullptr;

TEST_F(ReportCli, WritesTheReportOfTwoPasses) {
  ASSERT_EQ(RunCli(*dir_, "report cal.json pass1.csv pass2.csv -o out --noise-floor 70.5"), 0)
      << last_err;
  for (const char* stem : {"fig1_magnitude", "fig2_error", "fig3_histogram", "fig4_current_bias",
                           "fig5_coverage", "fig6_crossval"}) {
    const fs::path png = *dir_ / "out" / (std::string(stem) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_TRUE(fs::exists(*dir_ / "out" / (std::string(stem) + ".svg"))) << stem;
    const ImageStats s = ReadPngStats(png.string());
    EXPECT_GT(s.distinct_colors, 30) << stem;
    EXPECT_GT(s.non_background_fraction(), 0.02) << stem;
  }
  const std::string md = testing::ReadText(*dir_ / "out" / "summary.md");
  const auto cv = testing::FindTable(md, "data set");
  ASSERT_EQ(cv.size(), 3u);
  EXPECT_EQ(cv[1][1], "fit");  // recognised by the file's SHA-256
  EXPECT_EQ(cv[2][1], "held out");
  // Every written file is listed on stdout.
  const std::string out = last_out;
  EXPECT_NE(out.find("summary.html"), std::string::npos);
}

TEST_F(ReportCli, ABinnedCalibrationDrawsItsPerBinParameters) {
  // Four days whose bias drifts: daily bins; the report draws the bias per bin, and only that.
  ASSERT_EQ(RunCli(*dir_,
                   "simulate --duration 345600 --rate 0.02 --field dipole "
                   "--bias-drift-nT-per-day 5 -5 5 -o drift.csv"),
            0);
  ASSERT_EQ(RunCli(*dir_,
                   "calibrate drift.csv --aux i_px_A,i_nx_A,i_py_A,i_ny_A --ref-column bref_nT "
                   "--time-column unix_s --bins day -o bins.json"),
            0)
      << last_err;
  ASSERT_EQ(RunCli(*dir_, "report bins.json drift.csv -o binned --no-svg"), 0) << last_err;
  const fs::path png = *dir_ / "binned" / "fig9_bins_bias.png";
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(ReadPngStats(png.string()).distinct_colors, 30);
  EXPECT_FALSE(fs::exists(*dir_ / "binned" / "fig9_bins_scale.png"));
  EXPECT_FALSE(fs::exists(*dir_ / "binned" / "fig8_time_shift.png"));
  EXPECT_NE(testing::ReadText(*dir_ / "binned" / "summary.md").find("fig9_bins_bias.png"),
            std::string::npos);
}

TEST_F(ReportCli, AMissingChannelIsExitCodeOneNamingIt) {
  // pass1.csv read without its i_py column: --aux names a channel the file lacks.
  EXPECT_EQ(RunCli(*dir_, "report cal.json pass1.csv --aux i_px,i_nx,i_zz,i_ny -o bad"), 1);
  EXPECT_NE(last_err.find("i_zz"), std::string::npos)
      << last_err;
}

TEST_F(ReportCli, UsageErrorsAreExitCodeTwo) {
  EXPECT_EQ(RunCli(*dir_, "report cal.json"), 2);  // no data set
  EXPECT_EQ(RunCli(*dir_, "report cal.json pass1.csv --width"), 2);
}

TEST_F(ReportCli, AnUnreadableCalibrationIsExitCodeOne) {
  EXPECT_EQ(RunCli(*dir_, "report missing.json pass1.csv -o x"), 1);
  EXPECT_NE(last_err.find("missing.json"), std::string::npos);
}

}  // namespace
}  // namespace magcal::report
