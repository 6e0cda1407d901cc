#pragma once
// Axis ticks at "nice" values (1, 2 or 5 times a power of ten), after P. S. Heckbert, "Nice
// numbers for graph labels", Graphics Gems (1990).

#include <string>
#include <vector>

namespace magcal::report {

/// Ticks for an axis interval.
struct TickSet {
  double step = 0.0;              ///< spacing between ticks (data units), 1, 2 or 5 × 10^k
  std::vector<double> positions;  ///< tick values inside [lo, hi], increasing
  int decimals = 0;               ///< fractional digits a label needs to show the step exactly
};

/// About `target_count` ticks (>= 2) inside [lo, hi] (lo < hi, both finite). A degenerate
/// interval returns an empty set.
TickSet NiceTicks(double lo, double hi, int target_count = 6);

/// The interval [lo, hi] widened outward to the enclosing multiples of the nice step (so an
/// axis starts and ends on a tick). Returns {lo, hi} unchanged if degenerate.
std::pair<double, double> NiceRange(double lo, double hi, int target_count = 6);

/// A tick label with `decimals` fractional digits; "-0" is written "0".
std::string FormatTick(double value, int decimals);

}  // namespace magcal::report
