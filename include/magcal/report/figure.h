#pragma once
// One figure: a single plot panel with a title, labelled axes, a legend and data series (lines,
// points, histogram bins, grouped bars, filled cells), rendered with Cairo to PNG or SVG.
//
// A Figure is a value: it records what to draw and renders it on Save*, so nothing is shared
// between figures. Coordinates are data units; sizes are pixels of the PNG (points of the SVG).

#include <string>
#include <utility>
#include <vector>

#include "magcal/report/palette.h"

namespace magcal::report {

/// An axis tick at `value` (data units) with its own label (e.g. latitudes on a sin(lat) axis).
struct Tick {
  double value = 0.0;
  std::string label;
};

/// Thread-safety: a Figure is built by one thread (the setters mutate it); SavePng / SaveSvg are
/// const and may run concurrently on one object, or on distinct objects in many threads.
class Figure {
 public:
  /// A figure of width × height pixels (both >= 200).
  explicit Figure(int width_px = 1000, int height_px = 560);

  Figure& SetTitle(std::string title);
  /// Axis labels: the quantity and its unit, e.g. "|B| (µT)".
  Figure& SetXLabel(std::string label);
  Figure& SetYLabel(std::string label);
  /// Fixed axis ranges (lo < hi); without them the range covers the data (y widened to ticks).
  Figure& SetXRange(double lo, double hi);
  Figure& SetYRange(double lo, double hi);
  /// Explicit ticks instead of the automatic 1-2-5 ones.
  Figure& SetXTicks(std::vector<Tick> ticks);
  Figure& SetYTicks(std::vector<Tick> ticks);

  /// A polyline through (x[i], y[i]); a non-finite value breaks the line. Sizes must agree.
  Figure& AddLine(const std::vector<double>& x, const std::vector<double>& y, std::string label,
                  Color color, double width_px = 1.5, bool dashed = false);
  /// Filled dots of radius `radius_px`.
  Figure& AddPoints(const std::vector<double>& x, const std::vector<double>& y, std::string label,
                    Color color, double radius_px = 2.0);
  /// Histogram bins: edges.size() == counts.size() + 1, edges increasing.
  Figure& AddHistogram(const std::vector<double>& edges, const std::vector<double>& counts,
                       std::string label, Color fill);
  /// A filled rectangle in data coordinates (no legend entry), drawn beneath every series.
  Figure& AddCell(double x0, double y0, double x1, double y1, Color fill);
  /// Grouped bars: the x axis becomes one slot per category; each AddBars call adds one bar to
  /// every slot (values.size() == categories.size()), labelled above with `value_decimals`
  /// fractional digits (negative: no value labels).
  Figure& SetCategories(std::vector<std::string> categories);
  Figure& AddBars(const std::vector<double>& values, std::string label, Color fill,
                  int value_decimals = 0);
  /// A legend entry with no data (e.g. for cells drawn with AddCell).
  Figure& AddLegendEntry(std::string label, Color color, bool as_patch = true);

  /// Renders to a PNG / SVG file. Throws InputError naming the path if it cannot be written.
  void SavePng(const std::string& path) const;
  void SaveSvg(const std::string& path) const;

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  // What was set, read back (for tests and for callers that compose figures).
  const std::string& title() const { return title_; }
  const std::string& x_label() const { return x_label_; }
  /// The series' labels in the order added (legend-only entries included; "" for unlabelled).
  std::vector<std::string> labels() const;
  /// The fixed y range, or {0, 0} when the range follows the data.
  std::pair<double, double> fixed_y_range() const {
    return y_range_.fixed ? std::pair<double, double>{y_range_.lo, y_range_.hi}
                          : std::pair<double, double>{0.0, 0.0};
  }
  const std::vector<Tick>& x_ticks() const { return x_ticks_; }

 private:
  enum class Kind { kLine, kPoints, kHistogram, kBars, kLegendOnly };
  struct Series {
    Kind kind = Kind::kLine;
    std::vector<double> x, y;  // edges in x for histograms; values in y for bars
    std::string label;
    Color color;
    double size_px = 1.5;
    bool dashed = false;
    bool patch = true;
    int value_decimals = 0;
  };
  struct Cell {
    double x0, y0, x1, y1;
    Color fill;
  };
  struct Range {
    double lo = 0.0, hi = 1.0;
    bool fixed = false;
  };

  /// The plot area, data range, ticks and legend placement of one rendering (figure.cpp).
  struct Layout;

  // The steps of Render, in drawing order; `cr` is the cairo_t*, kept out of the header.
  void Render(void* cairo_context) const;
  void DataBounds(double* x_lo, double* x_hi, double* y_lo, double* y_hi) const;
  Layout ComputeLayout(void* cr) const;
  void DrawGrid(void* cr, const Layout& layout) const;
  void DrawCellsAndHistograms(void* cr, const Layout& layout) const;
  void DrawBars(void* cr, const Layout& layout) const;
  void DrawLinesAndPoints(void* cr, const Layout& layout) const;
  void DrawFrameAndLabels(void* cr, const Layout& layout) const;
  void DrawLegend(void* cr, const Layout& layout) const;

  int width_px_;
  int height_px_;
  std::string title_, x_label_, y_label_;
  Range x_range_, y_range_;
  std::vector<Tick> x_ticks_, y_ticks_;
  std::vector<std::string> categories_;
  std::vector<Series> series_;
  std::vector<Cell> cells_;
  int num_bar_series_ = 0;
};

}  // namespace magcal::report
