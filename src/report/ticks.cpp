#include "magcal/report/ticks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace magcal::report {
namespace {

// Heckbert's nice number: the 1-2-5 (×10^k) value closest to (round) or above (ceiling) x > 0.
double NiceNumber(double x, bool round) {
  const double exponent = std::floor(std::log10(x));
  const double fraction = x / std::pow(10.0, exponent);
  double nice;
  if (round) {
    nice = fraction < 1.5 ? 1.0 : fraction < 3.0 ? 2.0 : fraction < 7.0 ? 5.0 : 10.0;
  } else {
    nice = fraction <= 1.0 ? 1.0 : fraction <= 2.0 ? 2.0 : fraction <= 5.0 ? 5.0 : 10.0;
  }
  return nice * std::pow(10.0, exponent);
}

bool Degenerate(double lo, double hi) {
  return !std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo);
}

double NiceStep(double lo, double hi, int target_count) {
  target_count = std::max(target_count, 2);
  return NiceNumber((hi - lo) / (target_count - 1), true);
}

}  // namespace

TickSet NiceTicks(double lo, double hi, int target_count) {
  TickSet ticks;
  if (Degenerate(lo, hi)) return ticks;
  ticks.step = NiceStep(lo, hi, target_count);
  ticks.decimals = std::max(0, static_cast<int>(-std::floor(std::log10(ticks.step) + 1e-9)));
  const double first = std::ceil(lo / ticks.step - 1e-9);
  const double last = std::floor(hi / ticks.step + 1e-9);
  for (double k = first; k <= last; k += 1.0) ticks.positions.push_back(k * ticks.step);
  return ticks;
}

std::pair<double, double> NiceRange(double lo, double hi, int target_count) {
  if (Degenerate(lo, hi)) return {lo, hi};
  const double step = NiceStep(lo, hi, target_count);
  return {std::floor(lo / step + 1e-9) * step, std::ceil(hi / step - 1e-9) * step};
}

std::string FormatTick(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", std::clamp(decimals, 0, 12), value);
  std::string text = buffer;
  // "-0", "-0.00" -> "0", "0.00"
  if (text[0] == '-' && text.find_first_not_of("-0.") == std::string::npos) text.erase(0, 1);
  return text;
}

}  // namespace magcal::report
