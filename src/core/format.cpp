#include "magcal/core/format.h"

#include <algorithm>
#include <charconv>
#include <cstdio>

namespace magcal {

std::string FormatSignificant(double v, int significant_digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*g", std::clamp(significant_digits, 1, 17), v);
  return buffer;
}

std::string FormatFixed(double v, int decimals) {
  // %.17f of 1e308 needs 326 characters: measure first.
  const int d = std::clamp(decimals, 0, 17);
  const int n = std::snprintf(nullptr, 0, "%.*f", d, v);
  std::string out(static_cast<std::size_t>(std::max(n, 0)) + 1, '\0');
  std::snprintf(out.data(), out.size(), "%.*f", d, v);
  out.resize(static_cast<std::size_t>(std::max(n, 0)));
  return out;
}

std::string FormatShortest(double v) {
  char buffer[32];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

}  // namespace magcal
