#pragma once
// Time axes of real telemetry: lines broken where the data have gaps (so that a straight
// segment across a gap does not look like data), and clock-time labels in UTC when the times
// are absolute.

#include <string>
#include <vector>

#include "magcal/report/figure.h"

namespace magcal::report {

/// A line's points with a NaN inserted in both x and y wherever a step in x exceeds the gap
/// threshold, so that Figure::AddLine leaves the gap empty.
struct GappedLine {
  std::vector<double> x, y;
  int gaps = 0;  ///< NaNs inserted
};
/// `x` (increasing) and `y` of equal size; `max_gap` in x units, <= 0 for 3 × the median step.
/// Throws InputError if the sizes differ.
GappedLine BreakAtGaps(const std::vector<double>& x, const std::vector<double>& y,
                       double max_gap = 0.0);

/// True if `t_s` reads as Unix seconds of a real date (1980 to 2100): the data have absolute
/// times (a relative clock from boot or from the pass start is not).
bool IsAbsoluteTime(double t_s);

/// Ticks for an axis whose values are (t − start_unix_s) / seconds_per_unit over [0, span_s],
/// placed at round UTC times (multiples of 1 s … 1 day from UTC midnight; about 4–8 ticks)
/// and labelled with the UTC clock ("hh:mm:ss", "hh:mm", or "mm-dd" for spans over 3 days).
struct UtcAxis {
  std::vector<Tick> ticks;
  std::string label;  ///< e.g. "time (UTC, hh:mm), starting 2025-01-01"
};
UtcAxis UtcTimeAxis(double start_unix_s, double span_s, double seconds_per_unit);

}  // namespace magcal::report
