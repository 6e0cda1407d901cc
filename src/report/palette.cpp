#include "magcal/report/palette.h"

#include <algorithm>
#include <array>

namespace magcal::report {

Color SeriesColor(int i) {
  static constexpr std::array<Color, 6> kCycle = {
      okabe_ito::kBlue,          okabe_ito::kOrange,  okabe_ito::kBluishGreen,
      okabe_ito::kReddishPurple, okabe_ito::kSkyBlue, okabe_ito::kVermillion};
  const int n = static_cast<int>(kCycle.size());
  return kCycle[static_cast<std::size_t>(((i % n) + n) % n)];
}

Color Mix(const Color& a, const Color& b, double t) {
  t = std::clamp(t, 0.0, 1.0);
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

}  // namespace magcal::report
