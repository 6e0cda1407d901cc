// The report on real fits of simulated passes: the numbers in the summary are the calibration's,
// the figures are not blank, cross-validation agrees with workflow::CrossValidate and with the
// truth.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <regex>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/report/figure.h"
#include "magcal/report/image_stats.h"
#include "magcal/report/report.h"
#include "magcal/report/summary.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/file/calibration_file.h"
#include "magcal/workflow/validate/cross_validation.h"
#include "report_test_util.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;
using testing::Decimals;
using testing::FindTable;
using testing::ReadText;
using testing::TempDir;

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

sim::PassConfig PassConfigNumber(int k) {
  sim::PassConfig c;
  c.seed = static_cast<std::uint64_t>(k);
  c.duration_s = 6000.0;
  c.start_unix_s += 86400.0 * (k - 1);
  c.raan_deg = 30.0 + 40.0 * (k - 1);
  const Eigen::Vector3d rates[] = {{2.0, -1.5, 5.0}, {-3.0, 2.5, 1.0}, {1.0, 4.0, -2.5}};
  c.body_rate0_deg_s = rates[(k - 1) % 3];
  return c;
}

// Three passes of one sensor, every level fitted on the first (shared: fitting is the slow part).
class ReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    passes_ = new std::vector<sim::SimulatedPass>;
    for (int k = 1; k <= 3; ++k) {
      passes_->push_back(sim::SimulatePass(PassConfigNumber(k)));
      passes_->back().data.source = "pass" + std::to_string(k) + ".csv";
    }
    levels_ = new std::vector<FitResult>(CompareModelLevels(passes_->front().data));
  }
  static void TearDownTestSuite() {
    delete passes_;
    delete levels_;
  }

  static ReportInput Input(int num_sets) {
    ReportInput in;
    in.levels = *levels_;
    in.selected = static_cast<int>(in.levels.size()) - 1;  // full
    for (int k = 0; k < num_sets; ++k) in.datasets.push_back((*passes_)[k].data);
    in.fitted_source = "pass1.csv";
    in.calibration_source = "simulated";
    in.stated_noise_floor_nT = passes_->front().noise_floor_nT;
    return in;
  }

  static std::vector<sim::SimulatedPass>* passes_;
  static std::vector<FitResult>* levels_;
};
std::vector<sim::SimulatedPass>* ReportTest::passes_ = nullptr;
std::vector<FitResult>* ReportTest::levels_ = nullptr;

// Non-background pixels of an empty frame of the report's size with a title and both axis
// labels (what a figure shows when its data are missing): the baseline of ExpectPngNotBlank.
std::int64_t EmptyFrameInk() {
  const fs::path dir = TempDir("empty_frame");
  Figure f(1000, 560);
  f.SetTitle("|B| along the pass: uncalibrated and calibrated against the reference")
      .SetXLabel("time since start (s)")
      .SetYLabel("|B| (nT)");
  f.SetXRange(0, 9000).SetYRange(20000, 50000);
  f.SavePng((dir / "empty.png").string());
  const std::int64_t ink = ReadPngStats((dir / "empty.png").string()).non_background_pixels;
  fs::remove_all(dir);
  return ink;
}

void ExpectPngNotBlank(const fs::path& png) {
  static const std::int64_t empty_ink = EmptyFrameInk();
  ASSERT_TRUE(fs::exists(png)) << png;
  const ImageStats s = ReadPngStats(png.string());
  EXPECT_EQ(s.width_px, 1000) << png;
  EXPECT_GT(s.distinct_colors, 30) << png;  // text, palette colours, antialiasing
  // The data add ink beyond a titled, labelled empty frame: at least 1.5 % of the figure.
  EXPECT_GT(s.non_background_pixels, empty_ink + 8400)
      << png << " (empty frame: " << empty_ink << ")";
  EXPECT_LT(s.non_background_fraction(), 0.98) << png;  // not one colour
}

TEST_F(ReportTest, FitsAreUsableAndReachTheNoiseFloor) {
  ASSERT_EQ(levels_->size(), 4u);
  const FitResult& full = levels_->back();
  ASSERT_EQ(full.level, ModelLevel::kFull);
  ASSERT_TRUE(full.summary.IsUsable()) << full.summary.BriefReport();
  const double floor = passes_->front().noise_floor_nT;
  EXPECT_GT(full.rmse_after_nT, 0.8 * floor);
  EXPECT_LT(full.rmse_after_nT, 1.25 * floor);
}

TEST_F(ReportTest, OnePassWritesEveryFigureAndBothSummaries) {
  const fs::path dir = TempDir("one");
  ReportOptions options;
  options.output_dir = (dir / "out").string();  // created by the report
  // Progress: one report per figure slot, counting up to the total, the last one finished.
  std::vector<Progress> seen;
  options.progress = [&seen](const Progress& p) { seen.push_back(p); };
  const ReportSummary summary = WriteReport(Input(1), options);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.size(), seen.back().total);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].done, i + 1);
    EXPECT_EQ(seen[i].finished, i + 1 == seen.size());
    EXPECT_STREQ(seen[i].unit, "figures");
  }
  for (const char* stem :
       {"fig1_magnitude", "fig2_error", "fig3_histogram", "fig4_current_bias", "fig5_coverage"}) {
    ExpectPngNotBlank(dir / "out" / (std::string(stem) + ".png"));
    const std::string svg = ReadText(dir / "out" / (std::string(stem) + ".svg"));
    EXPECT_NE(svg.find("<svg"), std::string::npos) << stem;
    EXPECT_GT(svg.size(), 5000u) << stem;
  }
  EXPECT_FALSE(fs::exists(dir / "out" / "fig6_crossval.png"));  // one data set: no bars
  const std::string html = ReadText(dir / "out" / "summary.html");
  std::size_t embedded = 0;
  for (std::size_t p = html.find("data:image/png;base64,"); p != std::string::npos;
       p = html.find("data:image/png;base64,", p + 1)) {
    ++embedded;
  }
  EXPECT_EQ(embedded, 5u);
  EXPECT_EQ(summary.files.size(), 12u);  // 5 PNG + 5 SVG + md + html
  fs::remove_all(dir);
}

TEST_F(ReportTest, SummaryParametersAreTheCalibrationsToThePrintedPrecision) {
  const ReportInput in = Input(1);
  const ReportAnalysis a = Analyze(in);
  const std::string md = BuildSummary(in, a, {}).ToMarkdown();
  const auto table = FindTable(md, "parameter");
  const FitResult& fit = in.levels[static_cast<std::size_t>(in.selected)];
  const Eigen::VectorXd p = fit.model.Pack();
  ASSERT_EQ(table.size(), static_cast<std::size_t>(p.size()) + 1);  // header + one row each
  for (std::size_t row = 1; row < table.size(); ++row) {
    const std::size_t i = row - 1;
    const bool angle = i >= 3 && i <= 5;
    const double scale = angle ? kDegPerRad : 1.0;
    std::string name = fit.parameter_names[i];
    if (angle) name = name.substr(0, name.size() - 4) + "_deg";
    EXPECT_EQ(table[row][0], name);
    const double value = std::stod(table[row][1]);
    const double half_ulp = 0.5 * std::pow(10.0, -Decimals(table[row][1])) * (1 + 1e-9);
    EXPECT_NEAR(value, p(static_cast<Eigen::Index>(i)) * scale, half_ulp) << name;
    ASSERT_TRUE(fit.estimated[i]);  // the full level estimates everything
    const double sigma = std::stod(table[row][2]);
    const double sigma_half_ulp = 0.5 * std::pow(10.0, -Decimals(table[row][2])) * (1 + 1e-9);
    EXPECT_NEAR(sigma, fit.sigma(static_cast<Eigen::Index>(i)) * scale, sigma_half_ulp) << name;
    EXPECT_GT(sigma, 0.0) << name;  // two significant digits of σ are shown
  }
}

TEST_F(ReportTest, FixedParametersOfALowerLevelAreMarked) {
  ReportInput in = Input(1);
  in.selected = 0;  // bias only
  const std::string md = BuildSummary(in, Analyze(in), {}).ToMarkdown();
  const auto table = FindTable(md, "parameter");
  ASSERT_GE(table.size(), 10u);
  EXPECT_EQ(table[1][2], "fixed");  // a
  EXPECT_EQ(table[4][2], "fixed");  // rho
  EXPECT_NE(table[7][2], "fixed");  // bias_x
}

TEST_F(ReportTest, AccuracyTableIsTheCalibrationsRmseAndItsAngle) {
  const ReportInput in = Input(1);
  const std::string md = BuildSummary(in, Analyze(in), {}).ToMarkdown();
  const auto table = FindTable(md, "model level");
  ASSERT_EQ(table.size(), in.levels.size() + 2);  // header, uncalibrated, levels
  EXPECT_EQ(table[1][0], "uncalibrated");
  EXPECT_NEAR(std::stod(table[1][3]), in.levels.back().rmse_before_nT, 0.05 + 1e-9);
  for (std::size_t i = 0; i < in.levels.size(); ++i) {
    const FitResult& f = in.levels[i];
    const auto& row = table[i + 2];
    EXPECT_EQ(row[0], std::string(ToString(f.level)));
    EXPECT_NEAR(std::stod(row[3]), f.rmse_after_nT, 0.05 + 1e-9);
    // Angle = RMSE / |B| (rad) at 20 µT and 50 µT, in degrees.
    EXPECT_NEAR(std::stod(row[4]), f.rmse_after_nT / 20000.0 * kDegPerRad, 0.005 + 1e-9);
    EXPECT_NEAR(std::stod(row[5]), f.rmse_after_nT / 50000.0 * kDegPerRad, 0.005 + 1e-9);
    EXPECT_NEAR(std::stod(row[6]), f.bic, 0.05 + 1e-9 * std::abs(f.bic));
    EXPECT_EQ(row[7], i + 1 == in.levels.size() ? "yes" : "");
  }
}

TEST_F(ReportTest, InSampleRmseEqualsTheFitsOverAllSamples) {
  const ReportInput in = Input(1);
  const ReportAnalysis a = Analyze(in);
  for (std::size_t i = 0; i < in.levels.size(); ++i) {
    EXPECT_NEAR(a.sets[0].rmse_nT[i], in.levels[i].rmse_all_nT, 1e-6 * in.levels[i].rmse_all_nT)
        << ToString(in.levels[i].level);
  }
  EXPECT_NEAR(a.sets[0].rmse_raw_nT, in.levels.back().rmse_before_nT,
              1e-6 * in.levels.back().rmse_before_nT);
}

TEST_F(ReportTest, CurrentBiasMatchesTheTruth) {
  const ReportInput in = Input(1);
  const ReportAnalysis a = Analyze(in);
  ASSERT_EQ(a.current_bias_level, in.selected);
  const sim::SimulatedPass& pass = passes_->front();
  const Eigen::Matrix3Xd truth = pass.truth.s_nT_per_unit * pass.data.aux;
  ASSERT_EQ(a.current_bias_nT.cols(), truth.cols());
  const double rms_truth = std::sqrt(truth.squaredNorm() / truth.cols());
  const double rms_diff = std::sqrt((a.current_bias_nT - truth).squaredNorm() / truth.cols());
  EXPECT_GT(rms_truth, 300.0);  // the effect is there to be seen
  EXPECT_LT(rms_diff, 0.1 * rms_truth);
}

TEST_F(ReportTest, ThreePassesCrossValidationAgreesWithIoAndTheTruth) {
  const fs::path dir = TempDir("three");
  const ReportInput in = Input(3);
  ReportOptions options;
  options.output_dir = dir.string();
  const ReportSummary summary = WriteReport(in, options);
  for (const char* stem : {"fig1_magnitude", "fig2_error", "fig3_histogram", "fig4_current_bias",
                           "fig5_coverage", "fig6_crossval"}) {
    ExpectPngNotBlank(dir / (std::string(stem) + ".png"));
  }
  // An independent implementation of the same table.
  workflow::CalibrationFile file;
  file.levels = in.levels;
  file.selected = in.selected;
  file.meta.channel_names = in.levels.back().channel_names;
  const workflow::CrossValidationTable io_table = workflow::CrossValidate(file, in.datasets);
  ASSERT_EQ(io_table.rows.size(), 3u);
  const auto& sets = summary.analysis.sets;
  for (std::size_t s = 0; s < 3; ++s) {
    EXPECT_NEAR(sets[s].rmse_raw_nT, io_table.rows[s].rmse_before_nT, 1e-6 * sets[s].rmse_raw_nT);
    for (std::size_t l = 0; l < in.levels.size(); ++l) {
      EXPECT_NEAR(sets[s].rmse_nT[l], io_table.rows[s].rmse_after_nT[l], 1e-6 * sets[s].rmse_nT[l]);
    }
    // Same sensor on every pass: the time-varying calibration carries over to the noise floor.
    const double floor = (*passes_)[s].noise_floor_nT;
    EXPECT_LT(sets[s].rmse_nT.back(), 1.25 * floor) << sets[s].name;
    EXPECT_GT(sets[s].rmse_nT.back(), 0.8 * floor) << sets[s].name;
  }
  EXPECT_TRUE(sets[0].is_fit_set);
  EXPECT_FALSE(sets[1].is_fit_set);
  EXPECT_TRUE(summary.warnings.empty()) << summary.warnings.front();

  // The summary's table holds these numbers.
  const std::string md = ReadText(dir / "summary.md");
  const auto table = FindTable(md, "data set");
  ASSERT_EQ(table.size(), 4u);
  for (std::size_t s = 0; s < 3; ++s) {
    const auto& row = table[s + 1];
    EXPECT_EQ(row[0], sets[s].name);
    EXPECT_EQ(row[1], s == 0 ? "fit" : "held out");
    EXPECT_EQ(std::stol(row[2]), sets[s].num_samples);
    EXPECT_NEAR(std::stod(row[3]), sets[s].rmse_raw_nT, 0.05 + 1e-9);
    for (std::size_t l = 0; l < in.levels.size(); ++l) {
      EXPECT_NEAR(std::stod(row[4 + l]), sets[s].rmse_nT[l], 0.05 + 1e-9);
    }
  }
  // The HTML carries the same cells.
  const std::string html = ReadText(dir / "summary.html");
  for (std::size_t s = 1; s < table.size(); ++s) {
    for (std::size_t c = 2; c < table[s].size(); ++c) {
      EXPECT_NE(html.find("<td class=\"num\">" + table[s][c] + "</td>"), std::string::npos)
          << table[s][c];
    }
  }
  fs::remove_all(dir);
}

TEST_F(ReportTest, AHeldOutSetFromAnotherSensorDrawsAWarning) {
  ReportInput in = Input(2);
  sim::PassConfig other = PassConfigNumber(2);
  other.truth.bias_nT += Eigen::Vector3d(1500.0, -1200.0, 900.0);  // another hard-iron bias
  in.datasets[1] = sim::SimulatePass(other).data;
  in.datasets[1].source = "other_sensor.csv";
  const std::vector<std::string> warnings = ReportWarnings(in, Analyze(in));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("other_sensor.csv"), std::string::npos) << warnings[0];
}

TEST_F(ReportTest, AMissingChannelIsAnInputErrorNamingIt) {
  ReportInput in = Input(1);
  in.datasets[0].aux_names[2] = "renamed";
  try {
    Analyze(in);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.column(), "i_py");
    EXPECT_EQ(e.file(), "pass1.csv");
  }
}

TEST_F(ReportTest, ChannelsAreMatchedByNameInAnyOrder) {
  ReportInput in = Input(1);
  Dataset& d = in.datasets[0];
  d.aux.row(0).swap(d.aux.row(3));
  std::swap(d.aux_names[0], d.aux_names[3]);
  const ReportAnalysis a = Analyze(in);
  EXPECT_NEAR(a.sets[0].rmse_nT.back(), in.levels.back().rmse_all_nT,
              1e-6 * in.levels.back().rmse_all_nT);
}

TEST(ReportInput, InvalidInputIsRefused) {
  ReportInput in;
  std::string why;
  EXPECT_FALSE(in.IsValid(&why));
  EXPECT_THROW(Analyze(in), InputError);
  in.levels.push_back(FitResult{});
  in.levels.push_back(FitResult{});  // the same level twice
  in.datasets.push_back(Dataset{});
  EXPECT_FALSE(in.IsValid(&why));
  EXPECT_NE(why.find("twice"), std::string::npos);
  ReportOptions options;
  options.figure_size.width_px = 10;
  EXPECT_FALSE(options.IsValid(&why));
}

}  // namespace
}  // namespace magcal::report
