// Figures on data shaped like real telemetry: lines break at time gaps, absolute times are
// labelled in UTC, the current-bias figure shows each channel, the error figure is scaled for
// the selected level.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/report/figures.h"
#include "magcal/report/time_axis.h"
#include "magcal/sim/simulator.h"
#include "report_test_util.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;

TEST(BreakAtGaps, InsertsOneBreakPerGapAndKeepsEveryPoint) {
  std::vector<double> x, y;
  for (int i = 0; i < 10; ++i) x.push_back(i);
  for (int i = 20; i < 30; ++i) x.push_back(i);  // a gap of 11 steps
  for (double v : x) y.push_back(2 * v);
  const GappedLine g = BreakAtGaps(x, y);
  EXPECT_EQ(g.gaps, 1);
  ASSERT_EQ(g.x.size(), x.size() + 1);
  EXPECT_TRUE(std::isnan(g.x[10]) && std::isnan(g.y[10]));
  EXPECT_EQ(g.x[11], 20.0);
  EXPECT_EQ(g.y[11], 40.0);
  EXPECT_EQ(BreakAtGaps(x, y, 20.0).gaps, 0);  // an explicit threshold above the gap
  x.resize(10);
  y.resize(10);
  EXPECT_EQ(BreakAtGaps(x, y).gaps, 0);
  EXPECT_THROW(BreakAtGaps(x, {1.0}), std::invalid_argument);
}

TEST(UtcTimeAxis, LabelsReadBackAsTheTicksUtcTime) {
  EXPECT_TRUE(IsAbsoluteTime(1735689600.0));
  EXPECT_FALSE(IsAbsoluteTime(123.4));  // seconds since boot
  const double start = ParseIso8601Utc("2025-01-01T23:40:37Z");
  struct Case {
    double span_s, scale;
    const char* prefix;  // what a label lacks to be an ISO time
    const char* suffix;
  };
  for (const Case& c : {Case{3000, 60, "T", ":00Z"}, Case{40, 1, "T", "Z"},
                        Case{10 * 86400.0, 86400, "-", "T00:00:00Z"}}) {
    const UtcAxis axis = UtcTimeAxis(start, c.span_s, c.scale);
    ASSERT_GE(axis.ticks.size(), 2u) << c.span_s;
    EXPECT_LE(axis.ticks.size(), 9u) << c.span_s;
    EXPECT_NE(axis.label.find("2025-01-01"), std::string::npos) << axis.label;
    for (const Tick& t : axis.ticks) {
      EXPECT_GE(t.value, 0.0);
      EXPECT_LE(t.value * c.scale, c.span_s + 1e-6);
      const double tick_s = start + t.value * c.scale;
      // The label is the tick's UTC time (the date of the tick, which may be the next day).
      const std::string iso = FormatIso8601Utc(tick_s, 0);
      const std::string text = std::string(c.prefix) == "T"
                                   ? iso.substr(0, 10) + "T" + t.label + c.suffix
                                   : iso.substr(0, 4) + "-" + t.label + c.suffix;
      EXPECT_NEAR(ParseIso8601Utc(text), tick_s, 1e-6) << t.label << " " << c.span_s;
    }
  }
  EXPECT_TRUE(UtcTimeAxis(100.0, 3000, 60).ticks.empty());  // a relative clock: no UTC
}

// A short simulated pass (absolute times, 2010) with its four panel currents, every level fitted.
class RealDataFigures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::PassConfig c;
    c.duration_s = 3000.0;
    pass_ = new sim::SimulatedPass(sim::SimulatePass(c));
    pass_->data.source = "pass.csv";
    levels_ = new std::vector<FitResult>(CompareModelLevels(pass_->data));
  }
  static void TearDownTestSuite() {
    delete pass_;
    delete levels_;
  }
  static ReportInput Input(const Dataset& d) {
    ReportInput in;
    in.levels = *levels_;
    in.selected = static_cast<int>(in.levels.size()) - 1;
    in.datasets.push_back(d);
    return in;
  }
  /// The pass without samples [from, to): a telemetry dropout; or (from < 0) without every
  /// 30th sample: as many samples fewer, the same span, and no gap (2 s < 3 × the 1 s spacing).
  static Dataset WithGap(Eigen::Index from, Eigen::Index to) {
    const Dataset& d = pass_->data;
    std::vector<Eigen::Index> keep;
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      if (from >= 0 ? (i < from || i >= to) : (i % 30 != 15)) keep.push_back(i);
    }
    Dataset g = d;
    g.raw_nT = d.raw_nT(Eigen::all, keep);
    g.aux = d.aux(Eigen::all, keep);
    g.ref_nT = d.ref_nT(keep);
    g.time_s = d.time_s(keep);
    return g;
  }
  static sim::SimulatedPass* pass_;
  static std::vector<FitResult>* levels_;
};
sim::SimulatedPass* RealDataFigures::pass_ = nullptr;
std::vector<FitResult>* RealDataFigures::levels_ = nullptr;

// Path segments started in an SVG (Cairo writes "M x y" for each move-to).
int MoveTos(const Figure& f) {
  const fs::path dir = testing::TempDir("gap_svg");
  f.SaveSvg((dir / "f.svg").string());
  std::ifstream in(dir / "f.svg");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  fs::remove_all(dir);
  int n = 0;
  for (std::size_t at = s.find("M "); at != std::string::npos; at = s.find("M ", at + 1)) ++n;
  return n;
}

TEST_F(RealDataFigures, LinesBreakAtTimeGaps) {
  // Removing samples 1000..1099 (a 100 s dropout at 1 Hz) starts one more segment per line.
  const ReportInput gap = Input(WithGap(1000, 1100)), left = Input(WithGap(-1, 0));
  const ReportAnalysis ag = Analyze(gap), al = Analyze(left);
  const int levels = static_cast<int>(levels_->size());
  EXPECT_EQ(MoveTos(ErrorFigure(gap, ag)) - MoveTos(ErrorFigure(left, al)), levels);
  // Figure 1: the uncalibrated, constant, full and reference lines.
  EXPECT_EQ(MoveTos(MagnitudeFigure(gap, ag)) - MoveTos(MagnitudeFigure(left, al)), 4);
}

TEST_F(RealDataFigures, AbsoluteTimesAreLabelledInUtc) {
  const ReportInput in = Input(pass_->data);
  const Figure f = MagnitudeFigure(in, Analyze(in));
  EXPECT_NE(f.x_label().find("UTC"), std::string::npos) << f.x_label();
  EXPECT_NE(f.x_label().find("2010-12-01"), std::string::npos) << f.x_label();
  ASSERT_GE(f.x_ticks().size(), 2u);
  // A clock starting at 0 (seconds since the pass start): no UTC.
  Dataset rel = pass_->data;
  rel.time_s.array() -= rel.time_s(0);
  const ReportInput r = Input(rel);
  const Figure g = MagnitudeFigure(r, Analyze(r));
  EXPECT_EQ(g.x_label().find("UTC"), std::string::npos) << g.x_label();
  EXPECT_TRUE(g.x_ticks().empty());
}

TEST_F(RealDataFigures, CurrentBiasShowsEachChannelAndAShortTitle) {
  const ReportInput in = Input(pass_->data);
  const std::optional<Figure> f = CurrentBiasFigure(in, Analyze(in));
  ASSERT_TRUE(f.has_value());
  const std::vector<std::string> labels = f->labels();
  const std::vector<std::string>& channels = pass_->data.aux_names;
  ASSERT_EQ(labels.size(), channels.size() + 1);  // one per channel and the total
  for (std::size_t k = 0; k < channels.size(); ++k) {
    EXPECT_EQ(labels[k].rfind(channels[k], 0), 0u) << labels[k];
    EXPECT_EQ(f->title().find(channels[k]), std::string::npos) << f->title();
  }
  EXPECT_LT(f->title().size(), 70u);
}

TEST_F(RealDataFigures, ErrorFigureIsScaledForTheSelectedLevel) {
  const ReportInput in = Input(pass_->data);
  const ReportAnalysis a = Analyze(in);
  const Figure f = ErrorFigure(in, a);
  const auto [lo, hi] = f.fixed_y_range();
  const DatasetEvaluation& ev = a.sets.front();
  const std::size_t sel = static_cast<std::size_t>(in.selected);
  // The selected level's errors fill the axis: at least 99.5 % inside, and the range is within
  // 10 RMSE of it; the bias-only level's errors reach far beyond.
  Eigen::Index inside = 0;
  for (Eigen::Index i = 0; i < ev.residual_nT[sel].size(); ++i) {
    inside += (ev.residual_nT[sel][i] > lo && ev.residual_nT[sel][i] < hi) ? 1 : 0;
  }
  EXPECT_GE(inside, static_cast<Eigen::Index>(0.995 * ev.residual_nT[sel].size()));
  EXPECT_LT(hi, 10 * ev.rmse_nT[sel]);
  EXPECT_GT(ev.residual_nT.front().cwiseAbs().maxCoeff(), 3 * hi);
  EXPECT_NE(f.title().find("scaled to the selected level"), std::string::npos) << f.title();
}

}  // namespace
}  // namespace magcal::report
