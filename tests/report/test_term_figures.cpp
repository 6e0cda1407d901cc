// The report's figures of the model terms (residual against temperature, τ profile, per-bin
// parameters) on fits of simulated passes with each term: the figures carry the fit's numbers,
// draw more than an empty frame of the same size, and are absent when their term is.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/report/image_stats.h"
#include "magcal/report/report.h"
#include "magcal/report/term_figures.h"
#include "magcal/sim/simulator.h"
#include "report_test_util.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

ReportInput InputOf(const FitResult& fit, const Dataset& data) {
  ReportInput in;
  in.levels = {fit};
  in.datasets = {data};
  return in;
}

// Ink of an empty titled, labelled frame of the same size, with the axes fixed: the baseline a
// figure's data must add to.
std::int64_t EmptyFrameInk(const Figure& like) {
  const fs::path dir = TempDir("term_empty");
  Figure f(like.width_px(), like.height_px());
  f.SetTitle(like.title()).SetXLabel(like.x_label()).SetYLabel("y label of the same length (nT)");
  f.SetXRange(0, 1).SetYRange(0, 1);
  f.SavePng((dir / "empty.png").string());
  const std::int64_t ink = ReadPngStats((dir / "empty.png").string()).non_background_pixels;
  fs::remove_all(dir);
  return ink;
}

// The figure draws at least 1 % of its area beyond the empty frame.
void ExpectDrawn(const Figure& f, const std::string& name) {
  const fs::path dir = TempDir("term_" + name);
  f.SavePng((dir / "f.png").string());
  const ImageStats s = ReadPngStats((dir / "f.png").string());
  if (const char* keep = std::getenv("MAGCAL_KEEP_FIGURES")) {
    fs::copy_file(dir / "f.png", fs::path(keep) / (name + ".png"),
                  fs::copy_options::overwrite_existing);
  }
  fs::remove_all(dir);
  const std::int64_t empty = EmptyFrameInk(f);
  EXPECT_GT(s.non_background_pixels, empty + s.width_px * s.height_px / 100)
      << name << ": empty frame " << empty;
  EXPECT_GT(s.distinct_colors, 30) << name;
}

TEST(TermFigures, TemperatureResidualUsesTheFittedScaleAndIsFlat) {
  sim::PassConfig cfg;
  cfg.duration_s = 6000.0;
  cfg.temperature_swing_degC = 40.0;
  cfg.temperature_scale_per_degC = Eigen::Vector3d(200e-6, -200e-6, 150e-6);
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions opt;
  opt.temperature_channel = "temp_degC";
  opt.estimate_temperature_scale = true;
  const FitResult with_k = Calibrate(pass.data, opt);
  ASSERT_TRUE(with_k.summary.IsUsable()) << with_k.summary.BriefReport();
  const ReportInput in = InputOf(with_k, pass.data);
  const ReportAnalysis a = Analyze(in);
  EXPECT_EQ(ReportTemperatureChannel(in), "temp_degC");
  // With k the residual is the fit's (its RMS over every sample); without k it is larger.
  const Eigen::VectorXd r = TemperatureCorrectedResiduals(in, a);
  const double rms = std::sqrt(r.squaredNorm() / r.size());
  EXPECT_NEAR(rms / with_k.rmse_all_nT, 1.0, 1e-3);
  EXPECT_GT(a.sets[0].rmse_nT[0], 1.05 * rms);
  // ... and flat in temperature: the slope of r against θ is within 3σ of zero.
  const Eigen::MatrixXd u = ChannelsInOrder(pass.data, {"temp_degC"});
  const Eigen::ArrayXd th = u.row(0).transpose().array() - u.row(0).mean();
  const double slope = (th * r.array()).sum() / (th * th).sum();
  const double slope_sigma = rms / std::sqrt((th * th).sum());
  EXPECT_LT(std::abs(slope), 3 * slope_sigma);
  const std::optional<Figure> f = TemperatureResidualFigure(in, a);
  ASSERT_TRUE(f.has_value());
  EXPECT_NE(f->title().find("temp_degC"), std::string::npos);
  EXPECT_EQ(f->labels().size(), 4u);  // with and without k: points and means
  ExpectDrawn(*f, "temperature");
  // A calibration without a temperature channel has no figure 7 (nor 8, nor 9).
  const sim::SimulatedPass plain_pass = sim::SimulatePass(sim::PassConfig{});
  const ReportInput plain = InputOf(Calibrate(plain_pass.data), plain_pass.data);
  const ReportAnalysis pa = Analyze(plain);
  EXPECT_FALSE(TemperatureResidualFigure(plain, pa).has_value());
  EXPECT_FALSE(TimeShiftProfileFigure(plain).has_value());
  EXPECT_TRUE(BinFigureGroups(plain).empty());
}

TEST(TermFigures, TimeShiftProfileShowsTheEstimate) {
  sim::PassConfig cfg;
  cfg.duration_s = 4000.0;
  cfg.body_rate0_deg_s = Eigen::Vector3d(4.0, -3.0, 10.0);
  cfg.time_shift_s = 0.35;
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  FitOptions opt;
  opt.estimate_time_shift = true;
  opt.loss = LossFunction::kHuber;
  const FitResult fit = Calibrate(pass.data, opt);
  ASSERT_TRUE(fit.summary.IsUsable());
  ASSERT_GT(fit.time_shift_sigma_s, 0.0);
  const ReportInput in = InputOf(fit, pass.data);
  const std::optional<Figure> f = TimeShiftProfileFigure(in);
  ASSERT_TRUE(f.has_value());
  const std::vector<std::string> labels = f->labels();
  ASSERT_EQ(labels.size(), 4u);  // ±1σ band, profile, its points, estimate
  EXPECT_NE(labels[3].find("estimate"), std::string::npos);
  ExpectDrawn(*f, "time_shift");
  // The report writes it (and no temperature or bin figure).
  const fs::path dir = TempDir("term_report");
  ReportOptions options;
  options.output_dir = (dir / "out").string();
  options.write_svg = false;
  WriteReport(in, options);
  EXPECT_TRUE(fs::exists(dir / "out" / "fig8_time_shift.png"));
  EXPECT_FALSE(fs::exists(dir / "out" / "fig7_temperature.png"));
  EXPECT_FALSE(fs::exists(dir / "out" / "fig9_bins_bias.png"));
  fs::remove_all(dir);
}

TEST(TermFigures, PerBinBiasOverTimeWithErrorBars) {
  sim::PassConfig cfg;
  cfg.seed = 11;
  cfg.duration_s = 8 * 86400.0;
  cfg.rate_hz = 0.02;
  cfg.field_model = "dipole";
  cfg.bias_drift_nT_per_day = Eigen::Vector3d(5.0, -5.0, 5.0);
  const sim::SimulatedPass pass = sim::SimulatePass(cfg);
  BinSpec spec;  // UTC days
  const BinAssignment bins = AssignTimeBins(pass.data.time_s, spec);
  const BinnedFitResult r = CalibrateBinned(pass.data, bins, {});
  ASSERT_TRUE(r.fit.summary.IsUsable());
  ReportInput in = InputOf(r.fit, pass.data);
  in.bins = r.bins;
  in.per_bin_parameters = r.per_bin;
  ASSERT_EQ(BinFigureGroups(in), std::vector<std::string>{"bias"});
  EXPECT_FALSE(BinParametersFigure(in, "scale").has_value());
  const std::optional<Figure> f = BinParametersFigure(in, "bias");
  ASSERT_TRUE(f.has_value());
  // Error bars (unlabelled) and points for each axis.
  const std::vector<std::string> labels = f->labels();
  ASSERT_EQ(labels.size(), 6u);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(labels[2 * a], "");
    EXPECT_EQ(labels[2 * a + 1].rfind(std::string("bias_") + "xyz"[a] + "_nT (mean ", 0), 0u)
        << labels[2 * a + 1];
  }
  ExpectDrawn(*f, "bins");
  const fs::path dir = TempDir("term_bins");
  ReportOptions options;
  options.output_dir = (dir / "out").string();
  options.write_svg = false;
  WriteReport(in, options);
  EXPECT_TRUE(fs::exists(dir / "out" / "fig9_bins_bias.png"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace magcal::report
