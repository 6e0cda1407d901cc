// The slow linear bias drift through the command line: simulate 30 days whose bias drifts
// 5 nT/day, calibrate with --drift, check the drift against the simulation's truth, apply and
// validate with it, and the refusals (with bins, without a time column, in an export).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/cli_fixture.h"
#include "common/run_cli.h"
#include "magcal/workflow/file/calibration_json.h"

namespace {

namespace fs = std::filesystem;
using magcal::testing::AppliedRmse;

class CliDrift : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string templ = (fs::temp_directory_path() / "magcal_drift_XXXXXX").string();
    dir_ = new fs::path(::mkdtemp(templ.data()));
    const auto r =
        Run("simulate --duration 2592000 --rate 0.02 --field dipole --seed 21 "
            "--bias-drift-nT-per-day 5,-5,5 -o sim.csv");
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
  }
  static magcal::testing::CliResult Run(const std::string& args) {
    magcal::testing::CliOptions o;
    o.workdir = dir_->string();
    return magcal::testing::RunCli(args, o);
  }
  static std::string P(const std::string& name) { return (*dir_ / name).string(); }
  static fs::path* dir_;
};
fs::path* CliDrift::dir_ = nullptr;

constexpr const char* kFit = " --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --time-column unix_s";

TEST_F(CliDrift, RecoversFiveNtPerDayAndApplyAndValidateUseIt) {
  auto c = Run(std::string("calibrate sim.csv") + kFit + " --drift -o cal.json");
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("Bias drift (t0 = "), std::string::npos) << c.out;
  const auto cal = magcal::workflow::ReadCalibrationJson(P("cal.json"));
  const magcal::FitResult& fit = cal.Selected();
  ASSERT_TRUE(fit.has_bias_drift);
  const Eigen::Vector3d truth(5.0, -5.0, 5.0);
  for (int a = 0; a < 3; ++a) {
    const double s = fit.bias_drift_sigma_nT_per_day[a];
    ASSERT_GT(s, 0.0);
    EXPECT_LT(std::abs(fit.bias_drift_nT_per_day[a] - truth[a]), 3 * s)
        << a << ": " << fit.bias_drift_nT_per_day[a] << " +/- " << s;
  }
  // Apply: every row with the bias of its time, as good as the fit itself (and better than a
  // calibration without the drift).
  auto a = Run("apply cal.json sim.csv -o applied.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  const double applied = AppliedRmse(P("applied.csv"));
  EXPECT_NEAR(applied / fit.rmse_all_nT, 1.0, 1e-3);
  ASSERT_EQ(Run(std::string("calibrate sim.csv") + kFit + " -o plain.json").status, 0);
  ASSERT_EQ(Run("apply plain.json sim.csv -o plain.csv").status, 0);
  EXPECT_GT(AppliedRmse(P("plain.csv")), 1.1 * applied);
  // Validate judges the drifting level with its drift: the fit's own RMSE.
  const auto v = Run("validate cal.json sim.csv --format csv");
  ASSERT_EQ(v.status, 0) << v.err;
  const std::string row = v.out.substr(v.out.find("sim.csv"));
  EXPECT_NEAR(std::stod(row.substr(row.rfind(',') + 1)) / fit.rmse_all_nT, 1.0, 1e-3) << row;
  // The flight-software export cannot hold a drift: refused, naming it.
  const auto e = Run("export cal.json --format px4 -o px4.params");
  EXPECT_EQ(e.status, 1);
  EXPECT_NE(e.err.find("--drift"), std::string::npos) << e.err;
  EXPECT_FALSE(fs::exists(*dir_ / "px4.params"));
}

TEST_F(CliDrift, UsageErrorsAndMissingTimes) {
  auto r = Run(std::string("calibrate sim.csv") + kFit + " --drift --bins day -o x.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("alternative"), std::string::npos) << r.err;
  r = Run(std::string("calibrate sim.csv") + kFit + " --drift-t0 0 -o x.json");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--drift only"), std::string::npos) << r.err;
  // A file without any time column: bad data for a drift (exit 1), nothing written.
  std::ifstream in(P("sim.csv"));
  std::ofstream out(P("notime.csv"));
  std::string line;
  for (int i = 0; i < 3000 && std::getline(in, line); ++i) {
    // Drop the first two columns (time_utc, unix_s).
    out << line.substr(line.find(',', line.find(',') + 1) + 1) << "\n";
  }
  out.close();
  r = Run("calibrate notime.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --drift -o x.json");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("time"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(*dir_ / "x.json"));
}

}  // namespace
