#include "magcal/report/figure.h"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <tuple>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/report/ticks.h"

namespace magcal::report {
namespace {

constexpr const char* kFontFamily = "DejaVu Sans";
constexpr double kTitleSize = 19.0;
constexpr double kLabelSize = 16.0;
constexpr double kTickSize = 14.0;
constexpr double kLegendSize = 14.0;
constexpr double kPad = 14.0;
constexpr double kTickLength = 6.0;
const Color kFrameColor{0.25, 0.25, 0.25};
const Color kGridColor{0.88, 0.88, 0.88};
const Color kTextColor{0.1, 0.1, 0.1};

void SetColor(cairo_t* cr, const Color& c) { cairo_set_source_rgb(cr, c.r, c.g, c.b); }

void SetFont(cairo_t* cr, double size, bool bold = false) {
  cairo_select_font_face(cr, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double TextWidth(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  return e.x_advance;
}

// Draws `text` with its anchor at (x, y): ax = 0 left, 0.5 centre, 1 right; ay = 0 top,
// 0.5 middle, 1 baseline-ish bottom (uses the font's ascent for a stable vertical placement).
void DrawText(cairo_t* cr, const std::string& text, double x, double y, double ax, double ay) {
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double w = TextWidth(cr, text);
  const double h = fe.ascent;
  cairo_move_to(cr, x - ax * w, y - ay * h + h);
  cairo_show_text(cr, text.c_str());
}

struct Transform {
  double left, top, width, height;  // plot area (pixels)
  double x_lo, x_hi, y_lo, y_hi;    // data range
  double X(double x) const { return left + (x - x_lo) / (x_hi - x_lo) * width; }
  double Y(double y) const { return top + height - (y - y_lo) / (y_hi - y_lo) * height; }
};

std::vector<Tick> AutoTicks(double lo, double hi, int target) {
  const TickSet set = NiceTicks(lo, hi, target);
  std::vector<Tick> ticks;
  for (double v : set.positions) ticks.push_back({v, FormatTick(v, set.decimals)});
  return ticks;
}

void CheckFinite(double v, const char* what) {
  if (!std::isfinite(v)) throw InputError(std::string("figure: ") + what + " is not finite");
}

void Expand(double v, double* lo, double* hi) {
  if (!std::isfinite(v)) return;
  *lo = std::min(*lo, v);
  *hi = std::max(*hi, v);
}

}  // namespace

Figure::Figure(int width_px, int height_px) : width_px_(width_px), height_px_(height_px) {
  if (width_px < 200 || height_px < 200) {
    throw InputError("figure: size must be at least 200 × 200 pixels");
  }
}

std::vector<std::string> Figure::labels() const {
  std::vector<std::string> out;
  for (const Series& s : series_) out.push_back(s.label);
  return out;
}

Figure& Figure::SetTitle(std::string title) {
  title_ = std::move(title);
  return *this;
}
Figure& Figure::SetXLabel(std::string label) {
  x_label_ = std::move(label);
  return *this;
}
Figure& Figure::SetYLabel(std::string label) {
  y_label_ = std::move(label);
  return *this;
}
Figure& Figure::SetXRange(double lo, double hi) {
  CheckFinite(lo, "x range");
  CheckFinite(hi, "x range");
  if (!(hi > lo)) throw InputError("figure: x range must have lo < hi");
  x_range_ = {lo, hi, true};
  return *this;
}
Figure& Figure::SetYRange(double lo, double hi) {
  CheckFinite(lo, "y range");
  CheckFinite(hi, "y range");
  if (!(hi > lo)) throw InputError("figure: y range must have lo < hi");
  y_range_ = {lo, hi, true};
  return *this;
}
Figure& Figure::SetXTicks(std::vector<Tick> ticks) {
  x_ticks_ = std::move(ticks);
  return *this;
}
Figure& Figure::SetYTicks(std::vector<Tick> ticks) {
  y_ticks_ = std::move(ticks);
  return *this;
}

Figure& Figure::AddLine(const std::vector<double>& x, const std::vector<double>& y,
                        std::string label, Color color, double width_px, bool dashed) {
  if (x.size() != y.size()) throw std::invalid_argument("figure: line x and y sizes differ");
  Series s;
  s.kind = Kind::kLine;
  s.x = x;
  s.y = y;
  s.label = std::move(label);
  s.color = color;
  s.size_px = width_px;
  s.dashed = dashed;
  s.patch = false;
  series_.push_back(std::move(s));
  return *this;
}

Figure& Figure::AddPoints(const std::vector<double>& x, const std::vector<double>& y,
                          std::string label, Color color, double radius_px) {
  if (x.size() != y.size()) throw std::invalid_argument("figure: point x and y sizes differ");
  Series s;
  s.kind = Kind::kPoints;
  s.x = x;
  s.y = y;
  s.label = std::move(label);
  s.color = color;
  s.size_px = radius_px;
  s.patch = false;
  series_.push_back(std::move(s));
  return *this;
}

Figure& Figure::AddHistogram(const std::vector<double>& edges, const std::vector<double>& counts,
                             std::string label, Color fill) {
  if (edges.size() != counts.size() + 1 || counts.empty()) {
    throw std::invalid_argument(
        "figure: a histogram needs counts.size() + 1 edges and at least one bin");
  }
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
    if (!(edges[i + 1] > edges[i])) throw InputError("figure: histogram edges must increase");
  }
  Series s;
  s.kind = Kind::kHistogram;
  s.x = edges;
  s.y = counts;
  s.label = std::move(label);
  s.color = fill;
  series_.push_back(std::move(s));
  return *this;
}

Figure& Figure::AddCell(double x0, double y0, double x1, double y1, Color fill) {
  cells_.push_back({std::min(x0, x1), std::min(y0, y1), std::max(x0, x1), std::max(y0, y1), fill});
  return *this;
}

Figure& Figure::SetCategories(std::vector<std::string> categories) {
  categories_ = std::move(categories);
  return *this;
}

Figure& Figure::AddBars(const std::vector<double>& values, std::string label, Color fill,
                        int value_decimals) {
  if (categories_.empty() || values.size() != categories_.size()) {
    throw std::invalid_argument("figure: bars need one value per category (SetCategories first)");
  }
  Series s;
  s.kind = Kind::kBars;
  s.y = values;
  s.label = std::move(label);
  s.color = fill;
  s.value_decimals = value_decimals;
  s.size_px = num_bar_series_++;  // index of the bar within its group
  series_.push_back(std::move(s));
  return *this;
}

Figure& Figure::AddLegendEntry(std::string label, Color color, bool as_patch) {
  Series s;
  s.kind = Kind::kLegendOnly;
  s.label = std::move(label);
  s.color = color;
  s.patch = as_patch;
  series_.push_back(std::move(s));
  return *this;
}

void Figure::DataBounds(double* x_lo, double* x_hi, double* y_lo, double* y_hi) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  *x_lo = kInf, *x_hi = -kInf, *y_lo = kInf, *y_hi = -kInf;
  for (const Series& s : series_) {
    switch (s.kind) {
      case Kind::kLine:
      case Kind::kPoints:
        for (std::size_t i = 0; i < s.x.size(); ++i) {
          if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
          Expand(s.x[i], x_lo, x_hi);
          Expand(s.y[i], y_lo, y_hi);
        }
        break;
      case Kind::kHistogram:
        Expand(s.x.front(), x_lo, x_hi);
        Expand(s.x.back(), x_lo, x_hi);
        Expand(0.0, y_lo, y_hi);
        for (double c : s.y) Expand(c, y_lo, y_hi);
        break;
      case Kind::kBars:
        Expand(0.0, y_lo, y_hi);
        for (double v : s.y) Expand(v * 1.08, y_lo, y_hi);  // room for the value label
        break;
      case Kind::kLegendOnly:
        break;
    }
  }
  for (const Cell& c : cells_) {
    Expand(c.x0, x_lo, x_hi);
    Expand(c.x1, x_lo, x_hi);
    Expand(c.y0, y_lo, y_hi);
    Expand(c.y1, y_lo, y_hi);
  }
  if (!categories_.empty()) {
    *x_lo = -0.5;
    *x_hi = static_cast<double>(categories_.size()) - 0.5;
  }
}

/// Everything Render computes before drawing: the data range, the ticks, where the legend
/// entries go and the plot area.
struct Figure::Layout {
  struct Placed {
    const Series* s;
    double x, row;
  };
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;  // data range
  std::vector<Tick> x_ticks, y_ticks;
  std::vector<Placed> placed;  // legend entries in rows under the title
  double swatch = 26.0, row_h = 0.0, title_h = 0.0, label_h = 0.0;
  Transform tf{};
};

void Figure::Render(void* context) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  // Background.
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const Layout layout = ComputeLayout(cr);
  // Title.
  if (!title_.empty()) {
    SetFont(cr, kTitleSize, true);
    SetColor(cr, kTextColor);
    DrawText(cr, title_, width_px_ / 2.0, kPad, 0.5, 0.0);
  }
  DrawGrid(cr, layout);
  // Data, clipped to the plot area.
  cairo_save(cr);
  cairo_rectangle(cr, layout.tf.left, layout.tf.top, layout.tf.width, layout.tf.height);
  cairo_clip(cr);
  DrawCellsAndHistograms(cr, layout);
  DrawBars(cr, layout);
  DrawLinesAndPoints(cr, layout);
  cairo_restore(cr);
  DrawFrameAndLabels(cr, layout);
  DrawLegend(cr, layout);
}

Figure::Layout Figure::ComputeLayout(void* context) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const double w = width_px_, h = height_px_;
  Layout out;
  // Data range.
  double x_lo, x_hi, y_lo, y_hi;
  DataBounds(&x_lo, &x_hi, &y_lo, &y_hi);
  if (!std::isfinite(x_lo)) x_lo = 0, x_hi = 1;
  if (!std::isfinite(y_lo)) y_lo = 0, y_hi = 1;
  if (x_hi <= x_lo) x_lo -= 0.5, x_hi += 0.5;
  if (y_hi <= y_lo) {
    const double d = std::max(std::abs(y_lo) * 0.05, 0.5);
    y_lo -= d, y_hi += d;
  }
  if (y_ticks_.empty() && !y_range_.fixed) {
    std::tie(y_lo, y_hi) = NiceRange(y_lo, y_hi, 7);
  }
  if (x_range_.fixed) x_lo = x_range_.lo, x_hi = x_range_.hi;
  if (y_range_.fixed) y_lo = y_range_.lo, y_hi = y_range_.hi;
  out.x_lo = x_lo, out.x_hi = x_hi, out.y_lo = y_lo, out.y_hi = y_hi;

  out.x_ticks = x_ticks_, out.y_ticks = y_ticks_;
  if (!categories_.empty() && out.x_ticks.empty()) {
    for (std::size_t i = 0; i < categories_.size(); ++i) {
      out.x_ticks.push_back({static_cast<double>(i), categories_[i]});
    }
  }
  if (out.x_ticks.empty()) out.x_ticks = AutoTicks(x_lo, x_hi, 8);
  if (out.y_ticks.empty()) out.y_ticks = AutoTicks(y_lo, y_hi, 7);

  // Legend layout: entries in rows under the title, so it never hides data.
  SetFont(cr, kLegendSize);
  cairo_font_extents_t legend_fe;
  cairo_font_extents(cr, &legend_fe);
  const double entry_gap = 22.0;
  out.row_h = legend_fe.height + 4.0;
  double cx = kPad + 60.0;
  int row = 0;
  for (const Series& s : series_) {
    if (s.label.empty()) continue;
    const double ew = out.swatch + 6.0 + TextWidth(cr, s.label);
    if (cx + ew > w - kPad && cx > kPad + 60.0) {
      ++row;
      cx = kPad + 60.0;
    }
    out.placed.push_back({&s, cx, static_cast<double>(row)});
    cx += ew + entry_gap;
  }
  const int legend_rows = out.placed.empty() ? 0 : static_cast<int>(out.placed.back().row) + 1;

  // Margins.
  SetFont(cr, kTitleSize, true);
  cairo_font_extents_t title_fe;
  cairo_font_extents(cr, &title_fe);
  SetFont(cr, kTickSize);
  cairo_font_extents_t tick_fe;
  cairo_font_extents(cr, &tick_fe);
  double y_tick_w = 0;
  for (const Tick& t : out.y_ticks) y_tick_w = std::max(y_tick_w, TextWidth(cr, t.label));
  SetFont(cr, kLabelSize);
  cairo_font_extents_t label_fe;
  cairo_font_extents(cr, &label_fe);
  out.label_h = label_fe.height;

  out.title_h = title_.empty() ? 0.0 : title_fe.height + 6.0;
  const double top = kPad + out.title_h + legend_rows * out.row_h + (legend_rows ? 8.0 : 0.0) + 4.0;
  const double left =
      kPad + (y_label_.empty() ? 0.0 : label_fe.height + 8.0) + y_tick_w + kTickLength + 6.0;
  const double bottom =
      kPad + (x_label_.empty() ? 0.0 : label_fe.height + 6.0) + tick_fe.height + kTickLength + 6.0;
  const double right = kPad + 16.0;
  out.tf = Transform{left, top, w - left - right, h - top - bottom, x_lo, x_hi, y_lo, y_hi};
  return out;
}

void Figure::DrawGrid(void* context, const Layout& layout) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const Transform& tf = layout.tf;
  cairo_set_line_width(cr, 1.0);
  SetColor(cr, kGridColor);
  for (const Tick& t : layout.y_ticks) {
    if (t.value < layout.y_lo || t.value > layout.y_hi) continue;
    cairo_move_to(cr, tf.left, std::round(tf.Y(t.value)) + 0.5);
    cairo_line_to(cr, tf.left + tf.width, std::round(tf.Y(t.value)) + 0.5);
  }
  if (categories_.empty()) {
    for (const Tick& t : layout.x_ticks) {
      if (t.value < layout.x_lo || t.value > layout.x_hi) continue;
      cairo_move_to(cr, std::round(tf.X(t.value)) + 0.5, tf.top);
      cairo_line_to(cr, std::round(tf.X(t.value)) + 0.5, tf.top + tf.height);
    }
  }
  cairo_stroke(cr);
}

void Figure::DrawCellsAndHistograms(void* context, const Layout& layout) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const Transform& tf = layout.tf;
  for (const Cell& c : cells_) {
    SetColor(cr, c.fill);
    const double x0 = tf.X(c.x0), x1 = tf.X(c.x1), y0 = tf.Y(c.y1), y1 = tf.Y(c.y0);
    cairo_rectangle(cr, x0, y0, x1 - x0, y1 - y0);
    cairo_fill(cr);
  }
  for (const Series& s : series_) {
    if (s.kind != Kind::kHistogram) continue;
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      const double x0 = tf.X(s.x[i]), x1 = tf.X(s.x[i + 1]);
      const double y0 = tf.Y(std::max(s.y[i], layout.y_lo)), yb = tf.Y(std::max(0.0, layout.y_lo));
      if (!(s.y[i] > 0)) continue;
      cairo_rectangle(cr, x0, y0, x1 - x0, yb - y0);
      SetColor(cr, Mix(s.color, {1, 1, 1}, 0.25));
      cairo_fill_preserve(cr);
      SetColor(cr, Mix(s.color, {0, 0, 0}, 0.35));
      cairo_set_line_width(cr, 0.8);
      cairo_stroke(cr);
    }
  }
}

void Figure::DrawBars(void* context, const Layout& layout) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const Transform& tf = layout.tf;
  const double group = 0.8;
  for (const Series& s : series_) {
    if (s.kind != Kind::kBars) continue;
    const double bw = group / num_bar_series_;
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      const double xc = static_cast<double>(i) - group / 2 + bw * (s.size_px + 0.5);
      const double x0 = tf.X(xc - bw * 0.45), x1 = tf.X(xc + bw * 0.45);
      const double y0 = tf.Y(s.y[i]), yb = tf.Y(std::max(0.0, layout.y_lo));
      cairo_rectangle(cr, x0, y0, x1 - x0, yb - y0);
      SetColor(cr, s.color);
      cairo_fill(cr);
      if (s.value_decimals >= 0) {
        SetFont(cr, kTickSize - 1.0);
        SetColor(cr, kTextColor);
        DrawText(cr, FormatTick(s.y[i], s.value_decimals), (x0 + x1) / 2, y0 - 3.0, 0.5, 1.0);
      }
    }
  }
}

void Figure::DrawLinesAndPoints(void* context, const Layout& layout) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const Transform& tf = layout.tf;
  for (const Series& s : series_) {
    if (s.kind == Kind::kLine) {
      SetColor(cr, s.color);
      cairo_set_line_width(cr, s.size_px);
      cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
      if (s.dashed) {
        const double dashes[] = {7.0, 4.0};
        cairo_set_dash(cr, dashes, 2, 0.0);
      }
      bool pen_down = false;
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
          pen_down = false;
          continue;
        }
        if (pen_down) {
          cairo_line_to(cr, tf.X(s.x[i]), tf.Y(s.y[i]));
        } else {
          cairo_move_to(cr, tf.X(s.x[i]), tf.Y(s.y[i]));
          pen_down = true;
        }
      }
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0.0);
    } else if (s.kind == Kind::kPoints) {
      SetColor(cr, s.color);
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        cairo_new_sub_path(cr);
        cairo_arc(cr, tf.X(s.x[i]), tf.Y(s.y[i]), s.size_px, 0, kTwoPi);
      }
      cairo_fill(cr);
    }
  }
}

void Figure::DrawFrameAndLabels(void* context, const Layout& layout) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const Transform& tf = layout.tf;
  // Frame and ticks.
  SetColor(cr, kFrameColor);
  cairo_set_line_width(cr, 1.2);
  cairo_rectangle(cr, tf.left, tf.top, tf.width, tf.height);
  cairo_stroke(cr);
  SetFont(cr, kTickSize);
  for (const Tick& t : layout.x_ticks) {
    if (t.value < layout.x_lo - 1e-12 || t.value > layout.x_hi + 1e-12) continue;
    const double px = tf.X(t.value);
    SetColor(cr, kFrameColor);
    cairo_move_to(cr, px, tf.top + tf.height);
    cairo_line_to(cr, px, tf.top + tf.height + kTickLength);
    cairo_stroke(cr);
    SetColor(cr, kTextColor);
    DrawText(cr, t.label, px, tf.top + tf.height + kTickLength + 3.0, 0.5, 0.0);
  }
  for (const Tick& t : layout.y_ticks) {
    if (t.value < layout.y_lo - 1e-12 || t.value > layout.y_hi + 1e-12) continue;
    const double py = tf.Y(t.value);
    SetColor(cr, kFrameColor);
    cairo_move_to(cr, tf.left - kTickLength, py);
    cairo_line_to(cr, tf.left, py);
    cairo_stroke(cr);
    SetColor(cr, kTextColor);
    DrawText(cr, t.label, tf.left - kTickLength - 4.0, py, 1.0, 0.5);
  }
  // Axis labels.
  SetFont(cr, kLabelSize);
  SetColor(cr, kTextColor);
  if (!x_label_.empty()) {
    DrawText(cr, x_label_, tf.left + tf.width / 2, height_px_ - kPad - layout.label_h + 2.0, 0.5,
             0.0);
  }
  if (!y_label_.empty()) {
    cairo_save(cr);
    cairo_translate(cr, kPad, tf.top + tf.height / 2);
    cairo_rotate(cr, -kHalfPi);
    DrawText(cr, y_label_, 0, 0, 0.5, 0.0);
    cairo_restore(cr);
  }
}

void Figure::DrawLegend(void* context, const Layout& layout) const {
  cairo_t* cr = static_cast<cairo_t*>(context);
  const double swatch = layout.swatch;
  SetFont(cr, kLegendSize);
  const double legend_top = kPad + layout.title_h + 4.0;
  for (const Layout::Placed& p : layout.placed) {
    const double ry = legend_top + p.row * layout.row_h;
    const double mid = ry + layout.row_h / 2;
    SetColor(cr, p.s->color);
    const bool patch = p.s->patch || p.s->kind == Kind::kHistogram || p.s->kind == Kind::kBars;
    if (patch) {
      cairo_rectangle(cr, p.x + 4, mid - 6, swatch - 8, 12);
      cairo_fill(cr);
    } else if (p.s->kind == Kind::kPoints) {
      cairo_arc(cr, p.x + swatch / 2, mid, std::max(3.0, p.s->size_px + 1), 0, kTwoPi);
      cairo_fill(cr);
    } else {
      cairo_set_line_width(cr, std::max(2.0, p.s->size_px));
      if (p.s->dashed) {
        const double dashes[] = {6.0, 3.0};
        cairo_set_dash(cr, dashes, 2, 0.0);
      }
      cairo_move_to(cr, p.x, mid);
      cairo_line_to(cr, p.x + swatch, mid);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0.0);
    }
    SetColor(cr, kTextColor);
    DrawText(cr, p.s->label, p.x + swatch + 6.0, mid, 0.0, 0.5);
  }
}

void Figure::SavePng(const std::string& path) const {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px_, height_px_),
      &cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()),
                                                        &cairo_destroy);
  Render(cr.get());
  cairo_surface_flush(surface.get());
  const cairo_status_t status = cairo_surface_write_to_png(surface.get(), path.c_str());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw InputError(std::string("cannot write PNG: ") + cairo_status_to_string(status), path);
  }
}

void Figure::SaveSvg(const std::string& path) const {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_svg_surface_create(path.c_str(), width_px_, height_px_), &cairo_surface_destroy);
  if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS) {
    throw InputError(std::string("cannot write SVG: ") +
                         cairo_status_to_string(cairo_surface_status(surface.get())),
                     path);
  }
  {
    std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()),
                                                          &cairo_destroy);
    Render(cr.get());
  }
  cairo_surface_finish(surface.get());
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw InputError(std::string("cannot write SVG: ") + cairo_status_to_string(status), path);
  }
}

}  // namespace magcal::report
