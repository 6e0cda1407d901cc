// Parameters that change with time through the command line: simulate a drifting bias,
// calibrate with daily bins and with bins by a column, check every bin against the simulation's
// truth, apply and validate each sample under its bin, and the refusals (a sample outside every
// bin, contradictory flags) with their exit codes and no output left behind.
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

class CliBins : public magcal::testing::CliFixture {
 protected:
  magcal::testing::CliResult Run(const std::string& args) {
    magcal::testing::CliOptions o;
    o.workdir = work_.string();
    return magcal::testing::RunCli(args, o);
  }
  /// Three days at 0.02 Hz whose bias drifts by 20, -20, 10 nT/day.
  void SimulateThreeDays() {
    const auto r =
        Run("simulate --duration 259200 --rate 0.02 --field dipole --bias-drift-nT-per-day "
            "20,-20,10 -o sim.csv");
    ASSERT_EQ(r.status, 0) << r.err;
  }
};

constexpr const char* kFit = " --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT";

TEST_F(CliBins, DailyBinsRecoverTheSimulatedDriftAndApplyOnlyInsideTheirBins) {
  SimulateThreeDays();
  const auto truth = magcal::workflow::ReadCalibrationJson(P("sim.truth.json"));
  ASSERT_TRUE(truth.bins.has_value());
  ASSERT_EQ(truth.bins->bins.size(), 3u);
  const auto r = Run(std::string("calibrate sim.csv") + kFit + " --bins day -o cal.json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Per-bin parameters (3 bins by days"), std::string::npos) << r.out;
  const auto cal = magcal::workflow::ReadCalibrationJson(P("cal.json"));
  ASSERT_TRUE(cal.bins.has_value());
  ASSERT_EQ(cal.bins->bins.size(), 3u);
  for (std::size_t j = 0; j < 3; ++j) {
    const auto& fit = cal.bins->bins[j];
    const auto& want = truth.bins->bins[j];
    EXPECT_EQ(fit.info.label, want.info.label);
    EXPECT_EQ(fit.info.begin_s, want.info.begin_s);
    for (int a = 0; a < 3; ++a) {
      const double sigma = fit.sigma[magcal::param::kBiasX + a];
      ASSERT_GT(sigma, 0.0);
      EXPECT_LT(std::abs(fit.model.bias_nT[a] - want.model.bias_nT[a]), 3 * sigma)
          << "bin " << j << " axis " << a;
    }
  }
  // Apply and validate: each sample under its day's model, as good as the fit itself.
  auto a = Run("apply cal.json sim.csv -o applied.csv");
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_LT(AppliedRmse(P("applied.csv")), 1.001 * cal.Selected().rmse_all_nT);
  const auto v = Run("validate cal.json sim.csv");
  ASSERT_EQ(v.status, 0) << v.err;
  EXPECT_NE(v.out.find("full*"), std::string::npos) << v.out;
  // A day the calibration has no bin for: refused, nothing written.
  ASSERT_EQ(Run("simulate --duration 3600 --rate 0.1 --field dipole --start 2010-12-05 -o late.csv")
                .status,
            0);
  a = Run("apply cal.json late.csv -o late_applied.csv");
  EXPECT_EQ(a.status, 1);
  EXPECT_NE(a.err.find("is in no bin of the binned calibration"), std::string::npos) << a.err;
  EXPECT_FALSE(fs::exists(dir_ / "late_applied.csv"));
  EXPECT_EQ(Run("validate cal.json late.csv").status, 1);
  // The shared part on the other day: its bias refitted with the shape and S held, at the
  // noise floor (about 70.5 nT); the binned level itself has no bin for that day (nan).
  const auto shared = Run("validate cal.json late.csv --refit-per-bin --format csv");
  ASSERT_EQ(shared.status, 0) << shared.err;
  EXPECT_NE(shared.out.find("rmse_after_shared-refit_nT"), std::string::npos) << shared.out;
  const std::string row = shared.out.substr(shared.out.find("late.csv"));
  EXPECT_NE(row.find("nan"), std::string::npos) << row;
  const double refit = std::stod(row.substr(row.rfind(',') + 1));
  EXPECT_GT(refit, 60.0);
  EXPECT_LT(refit, 75.0);
  EXPECT_EQ(Run("export cal.json --format px4 -o px4.params").status, 1);
  EXPECT_FALSE(fs::exists(dir_ / "px4.params"));
}

TEST_F(CliBins, BinsByAColumnNeedThatColumnToBeApplied) {
  SimulateThreeDays();
  // Six "passes" of 12 h: the column pass_id appended to every row.
  std::ifstream in(P("sim.csv"));
  std::ofstream out(P("passes.csv"));
  std::string line;
  std::getline(in, line);
  out << line << ",pass_id\n";
  double t0 = -1;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string utc, unix_s;
    std::getline(ss, utc, ',');
    std::getline(ss, unix_s, ',');
    const double t = std::stod(unix_s);
    if (t0 < 0) t0 = t;
    out << line << "," << static_cast<int>((t - t0) / 43200) << "\n";
  }
  out.close();
  auto r = Run(std::string("calibrate passes.csv") + kFit +
               " --bin-column pass_id --per-bin bias,scale -o cal.json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto cal = magcal::workflow::ReadCalibrationJson(P("cal.json"));
  ASSERT_TRUE(cal.bins.has_value());
  EXPECT_EQ(cal.bins->bins.size(), 6u);
  EXPECT_EQ(cal.bins->bins[5].info.label, "pass_id=5");
  EXPECT_EQ(cal.meta.channel_names.size(), 4u);  // the bin column is not a channel
  EXPECT_TRUE(cal.bins->per_bin_parameters[magcal::param::kA]);
  EXPECT_FALSE(cal.bins->per_bin_parameters[magcal::param::kRho]);
  EXPECT_EQ(Run("apply cal.json passes.csv -o applied.csv").status, 0);
  r = Run("apply cal.json sim.csv -o applied2.csv");  // no pass_id column
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("pass_id"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "applied2.csv"));
  EXPECT_EQ(Run("validate cal.json passes.csv").status, 0);
}

TEST_F(CliBins, ContradictoryBinFlagsAreUsageErrors) {
  SimulateThreeDays();
  const std::string base = std::string("calibrate sim.csv") + kFit;
  EXPECT_EQ(Run(base + " --bins day --level all -o c.json").status, 2);
  EXPECT_EQ(Run(base + " --bins fortnight -o c.json").status, 2);
  EXPECT_EQ(Run(base + " --bins -3 -o c.json").status, 2);
  EXPECT_EQ(Run(base + " --bins day --bin-column i_px -o c.json").status, 2);
  EXPECT_EQ(Run(base + " --bins day --per-bin colour -o c.json").status, 2);
  EXPECT_EQ(Run(base + " --bins day --time-shift -o c.json").status, 2);
  EXPECT_EQ(Run(base + " --bin-column i_px -o c.json").status, 2);  // also a channel
  EXPECT_FALSE(fs::exists(dir_ / "c.json"));
}

}  // namespace
