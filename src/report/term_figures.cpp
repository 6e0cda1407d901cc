#include "magcal/report/term_figures.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "magcal/core/format.h"
#include "magcal/core/time.h"

namespace magcal::report {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const FitResult& Chosen(const ReportInput& input) {
  return input.levels[static_cast<std::size_t>(input.selected)];
}

bool LooksLikeTemperature(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return name.find("temp") != std::string::npos || name.find("degc") != std::string::npos;
}

bool HasTemperatureScale(const FitResult& level) {
  return !level.temperature_channel.empty() &&
         level.temperature_scale_sigma_per_degC.maxCoeff() > 0.0;
}

/// At most ~`max` evenly spaced sample indices of n.
std::vector<Eigen::Index> Thin(Eigen::Index n, Eigen::Index max) {
  const Eigen::Index stride = std::max<Eigen::Index>(1, (n + max - 1) / max);
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < n; i += stride) idx.push_back(i);
  return idx;
}

/// Mean of y in `bins` equal bins of x over [lo, hi]: bin centres and means (bins with fewer than
/// 5 samples left out).
void BinnedMean(const Eigen::VectorXd& x, const Eigen::VectorXd& y, int bins,
                std::vector<double>* cx, std::vector<double>* my) {
  const double lo = x.minCoeff(), hi = x.maxCoeff();
  if (!(hi > lo)) return;
  std::vector<double> sum(static_cast<std::size_t>(bins), 0.0);
  std::vector<int> count(static_cast<std::size_t>(bins), 0);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (!std::isfinite(y[i]) || !std::isfinite(x[i])) continue;
    const int b = std::min(bins - 1, static_cast<int>((x[i] - lo) / (hi - lo) * bins));
    sum[static_cast<std::size_t>(b)] += y[i];
    ++count[static_cast<std::size_t>(b)];
  }
  for (int b = 0; b < bins; ++b) {
    if (count[static_cast<std::size_t>(b)] < 5) continue;
    cx->push_back(lo + (b + 0.5) * (hi - lo) / bins);
    my->push_back(sum[static_cast<std::size_t>(b)] / count[static_cast<std::size_t>(b)]);
  }
}

/// One per-bin parameter to draw: packed index, legend label, factor to the plotted unit.
struct BinSeries {
  Eigen::Index index;
  std::string label;
  double scale;
  std::string unit;
};

std::vector<BinSeries> GroupSeries(const ReportInput& input, const std::string& group,
                                   std::string* y_label) {
  const std::vector<std::string> names = SensorModel::ParameterNames(Chosen(input).channel_names);
  std::vector<BinSeries> out;
  auto add = [&](Eigen::Index j, double scale, std::string unit) {
    if (static_cast<std::size_t>(j) < input.per_bin_parameters.size() &&
        input.per_bin_parameters[static_cast<std::size_t>(j)] && out.size() < 12) {
      out.push_back({j, names[static_cast<std::size_t>(j)], scale, std::move(unit)});
    }
  };
  // Each parameter about its mean over the bins, so that parameters of different sizes share
  // the axis and a drift shows; the mean is in the legend.
  if (group == "bias") {
    *y_label = "bias − its mean over the bins (nT)";
    for (int a = 0; a < 3; ++a) add(6 + a, 1.0, "nT");
  } else if (group == "scale") {
    *y_label = "scale factor − its mean over the bins (ppm)";
    for (int a = 0; a < 3; ++a) add(a, 1e6, "");
  } else if (group == "angles") {
    *y_label = "angle − its mean over the bins (µrad)";
    for (int a = 0; a < 3; ++a) add(3 + a, 1e6, "µrad");
  } else if (group == "channels") {
    *y_label = "S coefficient − its mean over the bins (nT per channel unit)";
    for (std::size_t j = 9; j < names.size(); ++j) add(static_cast<Eigen::Index>(j), 1.0, "");
  }
  return out;
}

}  // namespace

std::string ReportTemperatureChannel(const ReportInput& input) {
  const FitResult& level = Chosen(input);
  if (!level.temperature_channel.empty()) return level.temperature_channel;
  for (const std::string& name : level.channel_names) {
    if (LooksLikeTemperature(name)) return name;
  }
  return "";
}

Eigen::VectorXd TemperatureCorrectedResiduals(const ReportInput& input,
                                              const ReportAnalysis& analysis) {
  const FitResult& level = Chosen(input);
  const DatasetEvaluation& ev = analysis.sets.front();
  const Eigen::VectorXd& plain = ev.residual_nT[static_cast<std::size_t>(input.selected)];
  if (!HasTemperatureScale(level)) return plain;
  const Dataset data = ForLevel(input.datasets.front(), level);  // drift taken out
  const Eigen::MatrixXd& u = data.aux;
  const Eigen::VectorXd theta = ChannelsInOrder(data, {level.temperature_channel}).row(0);
  const Eigen::Matrix3d a = level.model.Correction();
  const Eigen::Vector3d& k = level.temperature_scale_per_degC;
  Eigen::VectorXd out(data.size());
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    Eigen::Vector3d z = data.raw_nT.col(i) - level.model.bias_nT;
    if (u.rows() > 0) z -= level.model.s_nT_per_unit * u.col(i);
    const double d = theta[i] - level.temperature_reference_degC;
    for (int j = 0; j < 3; ++j) z[j] /= 1.0 + k[j] * d;
    out[i] = (a * z).norm() - ev.ref_nT[i];
  }
  return out;
}

std::optional<Figure> TemperatureResidualFigure(const ReportInput& input,
                                                const ReportAnalysis& analysis, FigureSize size) {
  const std::string channel = ReportTemperatureChannel(input);
  if (channel.empty()) return std::nullopt;
  const FitResult& level = Chosen(input);
  const Dataset& data = input.datasets.front();
  const Eigen::VectorXd theta = ChannelsInOrder(data, {channel}).row(0);
  const DatasetEvaluation& ev = analysis.sets.front();
  const Eigen::VectorXd& plain = ev.residual_nT[static_cast<std::size_t>(input.selected)];
  const bool with_k = HasTemperatureScale(level) && level.temperature_channel == channel;
  const Eigen::VectorXd corrected = with_k ? TemperatureCorrectedResiduals(input, analysis) : plain;

  Figure f(size.width_px, size.height_px);
  f.SetTitle("Magnitude residual against the temperature channel " + channel)
      .SetXLabel(channel + " (°C)")
      .SetYLabel("|B_cal| − R (nT)");
  const std::vector<Eigen::Index> idx = Thin(data.size(), 5000);
  auto points = [&](const Eigen::VectorXd& r, const std::string& label, Color c) {
    std::vector<double> x, y;
    for (Eigen::Index i : idx) {
      x.push_back(theta[i]);
      y.push_back(r[i]);
    }
    f.AddPoints(x, y, label, c, 1.6);
  };
  auto mean_line = [&](const Eigen::VectorXd& r, const std::string& label, Color c) {
    std::vector<double> x, y;
    BinnedMean(theta, r, 20, &x, &y);
    if (x.size() >= 2) f.AddLine(x, y, label, c, 2.5);
  };
  if (with_k) {
    points(plain, "without the temperature scale k", Mix(okabe_ito::kVermillion, {1, 1, 1}, 0.4));
    mean_line(plain, "mean without k, per 1/20 of the range", okabe_ito::kVermillion);
  }
  const Eigen::Vector3d kp = level.temperature_scale_per_degC * 1e6;
  const std::string label =
      with_k ? "with k = (" + FormatSignificant(kp[0], 3) + ", " + FormatSignificant(kp[1], 3) +
                   ", " + FormatSignificant(kp[2], 3) + ") ppm/°C"
             : std::string("selected level (") + std::string(ToString(level.level)) + ")";
  points(corrected, label, Mix(okabe_ito::kBlue, {1, 1, 1}, 0.4));
  mean_line(corrected, with_k ? "mean with k" : "mean per 1/20 of the range", okabe_ito::kBlue);
  return f;
}

std::optional<Figure> TimeShiftProfileFigure(const ReportInput& input, FigureSize size) {
  const FitResult& level = Chosen(input);
  const std::vector<double>& tau = level.time_shift_profile_s;
  const std::vector<double>& rms = level.time_shift_profile_rmse_nT;
  if (tau.size() < 2 || tau.size() != rms.size()) return std::nullopt;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : rms) {
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  if (!(hi >= lo)) return std::nullopt;
  const double pad = 0.08 * std::max(hi - lo, 1e-3 * std::max(1.0, hi));
  lo -= pad;
  hi += pad;
  Figure f(size.width_px, size.height_px);
  f.SetTitle("Time shift τ: RMS residual of the closed-form start over τ")
      .SetXLabel("time shift τ of the channels (s)")
      .SetYLabel("RMS magnitude residual (nT)")
      .SetXRange(tau.front(), tau.back())
      .SetYRange(lo, hi);
  const double t = level.time_shift_s, s = level.time_shift_sigma_s;
  if (s > 0) {
    f.AddCell(std::max(tau.front(), t - s), lo, std::min(tau.back(), t + s), hi,
              Mix(okabe_ito::kBluishGreen, {1, 1, 1}, 0.75));
    f.AddLegendEntry("±1σ = " + FormatSignificant(s, 3) + " s",
                     Mix(okabe_ito::kBluishGreen, {1, 1, 1}, 0.75));
  }
  f.AddLine(tau, rms, "profile (one closed-form solve per τ)", okabe_ito::kBlue, 1.8);
  f.AddPoints(tau, rms, "", okabe_ito::kBlue, 2.5);
  f.AddLine({t, t}, {lo, hi}, "estimate τ = " + FormatSignificant(t, 4) + " s (refined)",
            okabe_ito::kBluishGreen, 2.0, true);
  return f;
}

std::vector<std::string> BinFigureGroups(const ReportInput& input) {
  std::vector<std::string> out;
  if (input.bins.empty()) return out;
  for (const char* g : {"bias", "scale", "angles", "channels"}) {
    std::string unused;
    if (!GroupSeries(input, g, &unused).empty()) out.push_back(g);
  }
  return out;
}

std::optional<Figure> BinParametersFigure(const ReportInput& input, const std::string& group,
                                          FigureSize size) {
  if (input.bins.empty()) return std::nullopt;
  std::string y_label;
  const std::vector<BinSeries> series = GroupSeries(input, group, &y_label);
  if (series.empty()) return std::nullopt;
  // x: bin centres in days since the first bin's start; column bins at their values.
  const bool column = input.bins_by_column;
  const double t0 = input.bins.front().info.begin_s;
  std::vector<double> x;
  for (const BinFit& b : input.bins) {
    x.push_back(column ? b.info.column_value
                       : (0.5 * (b.info.begin_s + b.info.end_s) - t0) / kSecondsPerDay);
  }
  Figure f(size.width_px, size.height_px);
  f.SetTitle("Per-bin " + group + " over the bins (±1σ error bars), " +
             std::to_string(input.bins.size()) + " bins")
      .SetXLabel(column ? "bin (column value)" : "bin centre, days since the first bin's start")
      .SetYLabel(y_label);
  const double width = x.size() > 1 ? 0.15 * (x.back() - x.front()) / (x.size() - 1) : 0.1;
  for (std::size_t s = 0; s < series.size(); ++s) {
    const BinSeries& ser = series[s];
    const Color c = SeriesColor(static_cast<int>(s));
    double mean = 0.0;
    for (const BinFit& bin : input.bins) mean += bin.model.Pack()[ser.index];
    mean /= static_cast<double>(input.bins.size());
    std::vector<double> y, bx, by;
    for (std::size_t b = 0; b < input.bins.size(); ++b) {
      const BinFit& bin = input.bins[b];
      const double v = (bin.model.Pack()[ser.index] - mean) * ser.scale;
      const double sg = bin.sigma.size() > ser.index ? bin.sigma[ser.index] * ser.scale : 0.0;
      y.push_back(v);
      // The error bar: a vertical stroke and its two caps, separated from the next by NaN.
      bx.insert(bx.end(), {x[b], x[b], kNaN, x[b] - width, x[b] + width, kNaN, x[b] - width,
                           x[b] + width, kNaN});
      by.insert(by.end(), {v - sg, v + sg, kNaN, v - sg, v - sg, kNaN, v + sg, v + sg, kNaN});
    }
    f.AddLine(bx, by, "", c, 1.3);
    const std::string shown =
        ser.unit == "µrad" ? FormatSignificant(mean * 1e3, 4) + " mrad"
                           : FormatSignificant(mean, 6) + (ser.unit.empty() ? "" : " " + ser.unit);
    f.AddPoints(x, y, ser.label + " (mean " + shown + ")", c, 3.5);
  }
  return f;
}

}  // namespace magcal::report
