#include "magcal/report/figures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <numeric>

#include "magcal/core/angles.h"
#include "magcal/core/format.h"
#include "magcal/core/time.h"
#include "magcal/report/time_axis.h"

namespace magcal::report {
namespace {

constexpr Color kRawColor = okabe_ito::kVermillion;
constexpr Color kReferenceColor = okabe_ito::kBlack;

// One colour per model level, the same in every figure.
Color LevelColor(ModelLevel level) {
  switch (level) {
    case ModelLevel::kBias:
      return okabe_ito::kOrange;
    case ModelLevel::kBiasScale:
      return okabe_ito::kSkyBlue;
    case ModelLevel::kConstant:
      return okabe_ito::kReddishPurple;
    case ModelLevel::kFull:
      return okabe_ito::kBlue;
  }
  return okabe_ito::kBlack;
}

// The time axis of a data set: a unit that keeps tick labels short, and UTC clock labels when
// the times are absolute.
struct TimeAxis {
  double scale = 1.0;  // seconds per displayed unit
  std::string label;
  std::vector<Tick> utc_ticks;  // empty: numeric ticks
};

TimeAxis ChooseTimeAxis(const DatasetEvaluation& ev) {
  if (!ev.has_time) return {1.0, "sample number", {}};
  const double span = ev.elapsed_s.size() ? ev.elapsed_s.maxCoeff() : 0.0;
  TimeAxis axis{1.0, "time since the first sample (s)", {}};
  if (span > 48 * 3600.0) {
    axis = {kSecondsPerDay, "time since the first sample (days)", {}};
  } else if (span > 3 * 3600.0) {
    axis = {3600.0, "time since the first sample (h)", {}};
  } else if (span > 1200.0) {
    axis = {60.0, "time since the first sample (min)", {}};
  }
  if (IsAbsoluteTime(ev.start_s)) {
    UtcAxis utc = UtcTimeAxis(ev.start_s, span, axis.scale);
    if (utc.ticks.size() >= 2) {
      axis.label = std::move(utc.label);
      axis.utc_ticks = std::move(utc.ticks);
    }
  }
  return axis;
}

/// A figure over the time axis of `ev`: labels, range and (UTC) ticks.
Figure TimeFigure(const DatasetEvaluation& ev, const TimeAxis& axis, FigureSize size) {
  Figure f(size.width_px, size.height_px);
  f.SetXLabel(axis.label);
  const double span = ev.elapsed_s.size() ? ev.elapsed_s.maxCoeff() / axis.scale : 0.0;
  if (span > 0) f.SetXRange(0.0, span);
  if (!axis.utc_ticks.empty()) f.SetXTicks(axis.utc_ticks);
  return f;
}

/// A line over time, broken where the samples have a gap (more than 3 × the median spacing).
void AddTimeLine(Figure& f, const std::vector<double>& t, const std::vector<double>& y,
                 std::string label, Color color, double width_px, bool dashed = false) {
  const GappedLine g = BreakAtGaps(t, y);
  f.AddLine(g.x, g.y, std::move(label), color, width_px, dashed);
}

// Every `stride`-th sample, so very long sets stay light in SVG (a plotted line has at most
// ~20000 vertices; the summary's numbers always use every sample).
Eigen::Index Stride(Eigen::Index n) { return std::max<Eigen::Index>(1, (n + 19999) / 20000); }

std::vector<double> Take(const Eigen::VectorXd& v, double scale = 1.0) {
  const Eigen::Index stride = Stride(v.size());
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(v.size() / stride + 1));
  for (Eigen::Index i = 0; i < v.size(); i += stride) out.push_back(v(i) / scale);
  return out;
}

std::string ShortName(const std::string& name) {
  std::string base = std::filesystem::path(name).filename().string();
  if (base.empty()) base = name;
  if (base.size() > 28) base = base.substr(0, 25) + "...";
  return base;
}

/// Half the y range that shows a level's magnitude error: the larger of its 99.5 % quantile of
/// |error| and 4 × its RMSE, plus 10 % (0 if the error is empty or not finite).
double ErrorHalfRange(const Eigen::VectorXd& residual_nT, double rmse_nT) {
  std::vector<double> a;
  a.reserve(static_cast<std::size_t>(residual_nT.size()));
  for (Eigen::Index i = 0; i < residual_nT.size(); ++i) {
    if (std::isfinite(residual_nT[i])) a.push_back(std::abs(residual_nT[i]));
  }
  if (a.empty()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(0.995 * static_cast<double>(a.size() - 1));
  std::nth_element(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(k), a.end());
  const double half = 1.1 * std::max(a[k], std::isfinite(rmse_nT) ? 4.0 * rmse_nT : 0.0);
  return std::isfinite(half) ? half : 0.0;
}

const FitResult& Chosen(const ReportInput& input) {
  return input.levels[static_cast<std::size_t>(input.selected)];
}

}  // namespace

std::string LevelDisplayName(const FitResult& level) {
  switch (level.level) {
    case ModelLevel::kBias:
      return "bias only";
    case ModelLevel::kBiasScale:
      return "bias + scale";
    case ModelLevel::kConstant:
      return "constant (9 par.)";
    case ModelLevel::kFull:
      return "time-varying (" + std::to_string(level.model.num_parameters()) + " par.)";
  }
  return std::string(ToString(level.level));
}

Figure MagnitudeFigure(const ReportInput& input, const ReportAnalysis& analysis, FigureSize size) {
  const DatasetEvaluation& ev = analysis.sets.front();
  const TimeAxis axis = ChooseTimeAxis(ev);
  const std::vector<double> t = Take(ev.elapsed_s, axis.scale);
  Figure f = TimeFigure(ev, axis, size);
  f.SetTitle("Field magnitude, " + ShortName(ev.name)).SetYLabel("field magnitude |B| (µT)");
  AddTimeLine(f, t, Take(ev.raw_magnitude_nT, 1000.0), "uncalibrated", kRawColor, 1.4);
  for (int index : {analysis.constant_level, analysis.full_level}) {
    if (index < 0) continue;
    const FitResult& level = input.levels[static_cast<std::size_t>(index)];
    const Eigen::VectorXd magnitude = ev.residual_nT[static_cast<std::size_t>(index)] + ev.ref_nT;
    AddTimeLine(f, t, Take(magnitude, 1000.0), "calibrated, " + LevelDisplayName(level),
                LevelColor(level.level), 1.4);
  }
  AddTimeLine(f, t, Take(ev.ref_nT, 1000.0), "reference", kReferenceColor, 1.6, true);
  return f;
}

Figure ErrorFigure(const ReportInput& input, const ReportAnalysis& analysis, FigureSize size) {
  const DatasetEvaluation& ev = analysis.sets.front();
  const TimeAxis axis = ChooseTimeAxis(ev);
  const std::vector<double> t = Take(ev.elapsed_s, axis.scale);
  Figure f = TimeFigure(ev, axis, size);
  f.SetYLabel("|B_cal| − reference (nT)");
  // The y axis is scaled for the selected level (its 99.5 % quantile of |error| or 4 RMSE), so
  // that its error can be read; worse levels are clipped, their RMSE stays in the legend.
  const std::size_t sel = static_cast<std::size_t>(input.selected);
  const double half = ErrorHalfRange(ev.residual_nT[sel], ev.rmse_nT[sel]);
  int clipped = 0;
  for (std::size_t i = 0; i < input.levels.size(); ++i) {
    if (ErrorHalfRange(ev.residual_nT[i], ev.rmse_nT[i]) > half) ++clipped;
  }
  if (half > 0) f.SetYRange(-half, half);
  f.SetTitle("Magnitude error per model level, " + ShortName(ev.name) +
             (clipped > 0 ? " (scaled to the selected level)" : ""));
  // Worst first, so the best level is drawn on top.
  std::vector<std::size_t> order(input.levels.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return ev.rmse_nT[a] > ev.rmse_nT[b]; });
  for (std::size_t i : order) {
    const FitResult& level = input.levels[i];
    AddTimeLine(f, t, Take(ev.residual_nT[i]),
                LevelDisplayName(level) + ": RMSE " + FormatFixed(ev.rmse_nT[i], 0) + " nT" +
                    (i == sel ? " (selected)" : ""),
                LevelColor(level.level), 1.0);
  }
  return f;
}

Figure ResidualHistogramFigure(const ReportInput& input, const ReportAnalysis& analysis,
                               FigureSize size, int num_bins) {
  const DatasetEvaluation& ev = analysis.sets.front();
  const FitResult& chosen = Chosen(input);
  const Eigen::VectorXd& r = ev.residual_nT[static_cast<std::size_t>(input.selected)];
  const double n = static_cast<double>(r.size());
  if (num_bins <= 0) num_bins = std::clamp(static_cast<int>(2.0 * std::cbrt(n)), 10, 80);

  // Symmetric range: four fitted σ, or wider to hold 99.5 % of the residuals.
  std::vector<double> abs_r(r.data(), r.data() + r.size());
  for (double& v : abs_r) v = std::abs(v);
  std::sort(abs_r.begin(), abs_r.end());
  const double q995 = abs_r.empty() ? 0.0 : abs_r[static_cast<std::size_t>(0.995 * (n - 1))];
  const double sigma = chosen.rmse_after_nT;
  double half = std::max({4.0 * sigma, q995, 4.0 * input.stated_noise_floor_nT, 1e-9});
  const double width = 2 * half / num_bins;

  std::vector<double> edges(static_cast<std::size_t>(num_bins) + 1), counts(num_bins, 0.0);
  for (int i = 0; i <= num_bins; ++i) edges[static_cast<std::size_t>(i)] = -half + i * width;
  long outside = 0;
  for (Eigen::Index i = 0; i < r.size(); ++i) {
    const int bin = static_cast<int>(std::floor((r(i) + half) / width));
    if (bin < 0 || bin >= num_bins || !std::isfinite(r(i))) {
      ++outside;
      continue;
    }
    counts[static_cast<std::size_t>(bin)] += 1.0;
  }

  Figure f(size.width_px, size.height_px);
  std::string title =
      "Residuals of the " + LevelDisplayName(chosen) + " calibration, " + ShortName(ev.name);
  if (outside > 0) title += " (" + std::to_string(outside) + " outside the plot)";
  f.SetTitle(title).SetXLabel("|B_cal| − reference (nT)").SetYLabel("samples per bin");
  f.AddHistogram(edges, counts, "residuals (" + std::to_string(r.size()) + " samples)",
                 okabe_ito::kSkyBlue);
  auto gaussian = [&](double s, const std::string& label, Color color, bool dashed) {
    if (!(s > 0)) return;
    std::vector<double> x, y;
    for (int i = 0; i <= 400; ++i) {
      const double v = -half + 2 * half * i / 400.0;
      x.push_back(v);
      y.push_back(n * width * std::exp(-0.5 * v * v / (s * s)) / (s * std::sqrt(kTwoPi)));
    }
    f.AddLine(x, y, label, color, 2.2, dashed);
  };
  gaussian(sigma, "Gaussian of the fitted σ = " + FormatFixed(sigma, 1) + " nT",
           okabe_ito::kVermillion, false);
  gaussian(input.stated_noise_floor_nT,
           "stated noise floor σ = " + FormatFixed(input.stated_noise_floor_nT, 1) + " nT",
           okabe_ito::kBlack, true);
  return f;
}

std::optional<Figure> CurrentBiasFigure(const ReportInput& input, const ReportAnalysis& analysis,
                                        FigureSize size) {
  if (analysis.current_bias_level < 0 || analysis.current_bias_nT.cols() == 0) return std::nullopt;
  const DatasetEvaluation& ev = analysis.sets.front();
  const TimeAxis axis = ChooseTimeAxis(ev);
  const std::vector<double> t = Take(ev.elapsed_s, axis.scale);
  const FitResult& level = input.levels[static_cast<std::size_t>(analysis.current_bias_level)];
  // Each channel's contribution S_k·u_k(t), as its signed length along S_k: |S_k|·u_k (nT);
  // the channels go in the legend, not the title (five channel names clip a title).
  const Eigen::MatrixXd u = ChannelsInOrder(input.datasets.front(), level.channel_names);
  Figure f = TimeFigure(ev, axis, size);
  f.SetTitle("Current-induced bias per channel, " + ShortName(ev.name))
      .SetYLabel("|S_k|·u_k(t), along the channel's direction (nT)");
  for (int k = 0; k < level.model.num_channels(); ++k) {
    const double s_norm = level.model.s_nT_per_unit.col(k).norm();
    const Eigen::VectorXd c = s_norm * u.row(k).transpose();
    AddTimeLine(f, t, Take(c),
                level.channel_names[static_cast<std::size_t>(k)] + " (|S| " +
                    FormatSignificant(s_norm, 4) + " nT per unit)",
                SeriesColor(k), 1.4);
  }
  const Eigen::VectorXd total = analysis.current_bias_nT.colwise().norm().transpose();
  AddTimeLine(f, t, Take(total), "total |S·u|", kReferenceColor, 1.6, true);
  return f;
}

Figure CoverageFigure(const ReportInput& /*input*/, const ReportAnalysis& analysis,
                      FigureSize size) {
  const SphereCoverage& cov = analysis.coverage;
  Figure f(size.width_px, size.height_px);
  f.SetTitle("Direction coverage of the calibrated field: " +
             FormatFixed(100.0 * cov.occupied_fraction(), 0) + " % of " +
             std::to_string(cov.num_cells()) + " equal-area cells")
      .SetXLabel("longitude of the field direction in the sensor frame (deg)")
      .SetYLabel("latitude (deg, equal-area scale)");
  f.SetXRange(-180, 180).SetYRange(-1, 1);
  std::vector<Tick> x_ticks, y_ticks;
  for (int lon = -180; lon <= 180; lon += 60) x_ticks.push_back({double(lon), std::to_string(lon)});
  for (int lat = -90; lat <= 90; lat += 30) {
    y_ticks.push_back({std::sin(lat * kRadPerDeg), std::to_string(lat)});
  }
  f.SetXTicks(x_ticks).SetYTicks(y_ticks);

  long max_count = 1;
  for (int j = 0; j < cov.num_lat(); ++j) {
    for (int i = 0; i < cov.num_lon(); ++i) max_count = std::max(max_count, cov.count(i, j));
  }
  const Color light = Mix(okabe_ito::kSkyBlue, {1, 1, 1}, 0.75);
  const Color dark = Mix(okabe_ito::kSkyBlue, {1, 1, 1}, 0.15);
  for (int j = 0; j < cov.num_lat(); ++j) {
    for (int i = 0; i < cov.num_lon(); ++i) {
      const long c = cov.count(i, j);
      if (c == 0) continue;
      const double t =
          std::log1p(static_cast<double>(c)) / std::log1p(static_cast<double>(max_count));
      const double lon0 = -180.0 + 360.0 * i / cov.num_lon();
      const double lon1 = -180.0 + 360.0 * (i + 1) / cov.num_lon();
      const double s0 = -1.0 + 2.0 * j / cov.num_lat(), s1 = -1.0 + 2.0 * (j + 1) / cov.num_lat();
      f.AddCell(lon0, s0, lon1, s1, Mix(light, dark, t));
    }
  }
  f.AddLegendEntry("occupied cell (darker: more samples)", dark);
  std::vector<double> x, y;
  const Eigen::Index n = analysis.calibrated_nT.cols();
  const Eigen::Index stride = std::max<Eigen::Index>(1, n / 4000);
  for (Eigen::Index k = 0; k < n; k += stride) {
    double lon, lat;
    SphereCoverage::Direction(analysis.calibrated_nT.col(k), &lon, &lat);
    x.push_back(lon * kDegPerRad);
    y.push_back(std::sin(lat));
  }
  f.AddPoints(x, y,
              stride == 1 ? std::string("field direction")
                          : "field direction (1 in " + std::to_string(stride) + " samples)",
              okabe_ito::kBlue, 1.4);
  return f;
}

std::optional<Figure> CrossValidationFigure(const ReportInput& input,
                                            const ReportAnalysis& analysis, FigureSize size) {
  if (analysis.sets.size() < 2) return std::nullopt;
  std::vector<std::string> categories;
  for (const DatasetEvaluation& ev : analysis.sets) {
    categories.push_back(ShortName(ev.name) + (ev.is_fit_set ? " (fit)" : ""));
  }
  Figure f(size.width_px, size.height_px);
  f.SetTitle("Cross-validation: the calibration's levels applied to each data set")
      .SetXLabel("data set")
      .SetYLabel("RMSE of |B_cal| − reference (nT)");
  f.SetCategories(categories);
  for (std::size_t i = 0; i < input.levels.size(); ++i) {
    std::vector<double> values;
    for (const DatasetEvaluation& ev : analysis.sets) values.push_back(ev.rmse_nT[i]);
    f.AddBars(values, LevelDisplayName(input.levels[i]), LevelColor(input.levels[i].level), 0);
  }
  return f;
}

}  // namespace magcal::report
