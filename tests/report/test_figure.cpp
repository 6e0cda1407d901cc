#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "magcal/core/error.h"
#include "magcal/report/figure.h"
#include "magcal/report/image_stats.h"
#include "magcal/report/palette.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("magcal_test_figure_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

std::string ReadText(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Figure SineFigure() {
  std::vector<double> x, y1, y2;
  for (int i = 0; i <= 400; ++i) {
    x.push_back(i * 0.05);
    y1.push_back(std::sin(i * 0.05));
    y2.push_back(0.5 * std::cos(i * 0.05));
  }
  Figure f(800, 450);
  f.SetTitle("Sine and cosine").SetXLabel("time (s)").SetYLabel("amplitude (nT)");
  f.AddLine(x, y1, "sin", okabe_ito::kBlue, 3.0);
  f.AddLine(x, y2, "cos / 2", okabe_ito::kOrange, 3.0, true);
  return f;
}

TEST(Figure, LinePlotPngIsNotBlankAndShowsTheSeriesColours) {
  const fs::path dir = TempDir("line");
  const fs::path png = dir / "line.png";
  SineFigure().SavePng(png.string());
  const ImageStats s = ReadPngStats(png.string());
  EXPECT_EQ(s.width_px, 800);
  EXPECT_EQ(s.height_px, 450);
  EXPECT_GT(s.distinct_colors, 20);              // antialiased text and two colours
  EXPECT_GT(s.non_background_fraction(), 0.01);  // lines, text, frame
  EXPECT_LT(s.non_background_fraction(), 0.5);   // the background is still white
  fs::remove_all(dir);
}

TEST(Figure, DataLinesAddInkToTheSameAxes) {
  const fs::path dir = TempDir("empty");
  // Same axes, labels and ranges; only the two 3-px lines differ.
  Figure empty(800, 450);
  empty.SetTitle("Sine and cosine").SetXLabel("time (s)").SetYLabel("amplitude (nT)");
  empty.SetXRange(0, 20).SetYRange(-1, 1);
  empty.SavePng((dir / "empty.png").string());
  Figure sine = SineFigure();
  sine.SetXRange(0, 20).SetYRange(-1, 1);
  sine.SavePng((dir / "sine.png").string());
  const ImageStats e = ReadPngStats((dir / "empty.png").string());
  const ImageStats s = ReadPngStats((dir / "sine.png").string());
  EXPECT_GT(s.non_background_pixels, e.non_background_pixels + 2000);
  fs::remove_all(dir);
}

TEST(Figure, SvgIsAVectorFileWithTheRightSize) {
  const fs::path dir = TempDir("svg");
  const fs::path svg = dir / "line.svg";
  SineFigure().SaveSvg(svg.string());
  const std::string text = ReadText(svg);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("width=\"800"), std::string::npos);
  EXPECT_NE(text.find("height=\"450"), std::string::npos);
  EXPECT_NE(text.find("</svg>"), std::string::npos);
  EXPECT_NE(text.find("<path"), std::string::npos);
  fs::remove_all(dir);
}

// Non-background pixels of `f` beyond those of an empty frame of the same size, title, labels
// and ranges (`empty`): the ink of the data alone.
std::int64_t DataInk(const Figure& f, const Figure& empty, const fs::path& dir,
                     const std::string& name) {
  f.SavePng((dir / (name + ".png")).string());
  empty.SavePng((dir / (name + "_empty.png")).string());
  const ImageStats s = ReadPngStats((dir / (name + ".png")).string());
  const ImageStats e = ReadPngStats((dir / (name + "_empty.png")).string());
  EXPECT_EQ(s.width_px, e.width_px);
  EXPECT_EQ(e.background_rgb, 0xFFFFFFu) << name;  // the empty frame is white
  return s.non_background_pixels - e.non_background_pixels;
}

TEST(Figure, FilledCellCoversItsArea) {
  const fs::path dir = TempDir("cell");
  Figure empty(400, 300);
  empty.SetXRange(0, 1).SetYRange(0, 1);
  Figure f = empty;
  f.AddCell(0, 0, 1, 1, okabe_ito::kBluishGreen);
  f.SavePng((dir / "cell.png").string());
  empty.SavePng((dir / "empty.png").string());
  const ImageStats s = ReadPngStats((dir / "cell.png").string());
  const ImageStats e = ReadPngStats((dir / "empty.png").string());
  // The empty frame is white; the cell fills the plot area, which covers more than half of the
  // figure: green is now the most common colour, on more than half of the pixels.
  EXPECT_EQ(e.background_rgb, 0xFFFFFFu);
  EXPECT_EQ(s.background_rgb, 0x009E73u);
  EXPECT_GT(s.width_px * s.height_px - s.non_background_pixels, s.width_px * s.height_px / 2);
  fs::remove_all(dir);
}

TEST(Figure, HistogramBarsAndPointsRender) {
  const fs::path dir = TempDir("kinds");
  // Each figure beside its empty frame (same size and ranges): the data add ink of about their
  // drawn area (bars of tens of thousands of pixels, four 6-px dots of about 100 each).
  Figure he(600, 400);
  he.SetXRange(-2, 2).SetYRange(0, 7);
  Figure h = he;
  h.AddHistogram({-2, -1, 0, 1, 2}, {1, 5, 6, 2}, "counts", okabe_ito::kSkyBlue);
  EXPECT_GT(DataInk(h, he, dir, "h"), 20000);
  Figure be(600, 400);
  be.SetCategories({"set 1", "set 2", "set 3"}).SetYRange(0, 250);
  Figure b = be;
  b.AddBars({100, 200, 150}, "constant", okabe_ito::kBlue, 0);
  b.AddBars({60, 80, 70}, "full", okabe_ito::kOrange, 0);
  EXPECT_GT(DataInk(b, be, dir, "b"), 15000);
  Figure pe(600, 400);
  pe.SetXRange(-0.5, 3.5).SetYRange(-0.5, 3.5);
  Figure p = pe;
  p.AddPoints({0, 1, 2, 3}, {3, 1, 2, 0}, "dots", okabe_ito::kVermillion, 6.0);
  EXPECT_GT(DataInk(p, pe, dir, "p"), 300);
  for (const char* name : {"h.png", "b.png", "p.png"}) {
    EXPECT_GT(ReadPngStats((dir / name).string()).distinct_colors, 10) << name;
  }
  fs::remove_all(dir);
}

TEST(Figure, BadInputIsAnInputError) {
  Figure f;
  // A caller's bug (sizes that disagree): std::invalid_argument; bad values: InputError.
  EXPECT_THROW(f.AddLine({1, 2}, {1}, "x", okabe_ito::kBlue), std::invalid_argument);
  EXPECT_THROW(f.AddHistogram({0, 1}, {1, 2}, "h", okabe_ito::kBlue), std::invalid_argument);
  EXPECT_THROW(f.AddHistogram({1, 0}, {1}, "h", okabe_ito::kBlue), InputError);
  EXPECT_THROW(f.AddBars({1, 2}, "b", okabe_ito::kBlue), std::invalid_argument);  // no categories
  EXPECT_THROW(f.SetXRange(1, 1), InputError);
  EXPECT_THROW(Figure(10, 10), InputError);
  EXPECT_THROW(SineFigure().SavePng("/nonexistent-dir/x.png"), InputError);
  EXPECT_THROW(ReadPngStats("/nonexistent-dir/x.png"), InputError);
}

}  // namespace
}  // namespace magcal::report
