#include "magcal/report/time_axis.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "magcal/core/error.h"
#include "magcal/core/time.h"

namespace magcal::report {

GappedLine BreakAtGaps(const std::vector<double>& x, const std::vector<double>& y, double max_gap) {
  if (x.size() != y.size()) throw std::invalid_argument("a line needs as many x as y values");
  GappedLine out;
  if (!(max_gap > 0) && x.size() > 2) {
    std::vector<double> steps;
    for (std::size_t i = 1; i < x.size(); ++i) steps.push_back(x[i] - x[i - 1]);
    std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
    max_gap = 3.0 * steps[steps.size() / 2];
  }
  out.x.reserve(x.size());
  out.y.reserve(y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (i > 0 && max_gap > 0 && x[i] - x[i - 1] > max_gap) {
      out.x.push_back(std::nan(""));
      out.y.push_back(std::nan(""));
      ++out.gaps;
    }
    out.x.push_back(x[i]);
    out.y.push_back(y[i]);
  }
  return out;
}

bool IsAbsoluteTime(double t_s) {
  constexpr double k1980 = 315532800.0, k2100 = 4102444800.0;
  return std::isfinite(t_s) && t_s >= k1980 && t_s < k2100;
}

UtcAxis UtcTimeAxis(double start_unix_s, double span_s, double seconds_per_unit) {
  static constexpr double kSteps[] = {1,     2,     5,      10,     15,     30,     60,    120,
                                      300,   600,   900,    1800,   3600,   7200,   10800, 21600,
                                      43200, 86400, 172800, 432000, 864000, 2592000};
  UtcAxis axis;
  if (!(span_s > 0) || !(seconds_per_unit > 0) || !IsAbsoluteTime(start_unix_s)) return axis;
  double step = kSteps[std::size(kSteps) - 1];
  for (double s : kSteps) {
    if (span_s / s <= 8.0) {
      step = s;
      break;
    }
  }
  // Labels: the clock to the precision of the step; dates beyond three days.
  const bool days = span_s > 3 * kSecondsPerDay;
  const std::size_t from = days ? 5 : 11, length = days ? 5 : step < 60 ? 8 : 5;
  const double end = start_unix_s + span_s;
  for (double t = std::ceil(start_unix_s / step) * step; t <= end + 1e-6; t += step) {
    const std::string iso = FormatIso8601Utc(t, 0);  // 2025-01-01T00:00:00Z
    axis.ticks.push_back({(t - start_unix_s) / seconds_per_unit, iso.substr(from, length)});
  }
  const std::string day = FormatIso8601Utc(start_unix_s, 0).substr(0, 10);
  axis.label =
      days ? "date (UTC, mm-dd), from " + day
           : std::string("time (UTC, ") + (step < 60 ? "hh:mm:ss" : "hh:mm") + "), starting " + day;
  return axis;
}

}  // namespace magcal::report
