#pragma once
// Colours for figures: the Okabe–Ito palette (M. Okabe, K. Ito, "Color Universal Design", 2008),
// distinguishable under the common forms of colour-vision deficiency.

namespace magcal::report {

/// An opaque sRGB colour, each channel in [0, 1].
struct Color {
  double r = 0.0;
  double g = 0.0;
  double b = 0.0;
};

/// The eight Okabe–Ito colours (sRGB 0–255 values / 255).
namespace okabe_ito {
inline constexpr Color kBlack{0.0, 0.0, 0.0};
inline constexpr Color kOrange{230 / 255.0, 159 / 255.0, 0.0};
inline constexpr Color kSkyBlue{86 / 255.0, 180 / 255.0, 233 / 255.0};
inline constexpr Color kBluishGreen{0.0, 158 / 255.0, 115 / 255.0};
inline constexpr Color kYellow{240 / 255.0, 228 / 255.0, 66 / 255.0};
inline constexpr Color kBlue{0.0, 114 / 255.0, 178 / 255.0};
inline constexpr Color kVermillion{213 / 255.0, 94 / 255.0, 0.0};
inline constexpr Color kReddishPurple{204 / 255.0, 121 / 255.0, 167 / 255.0};
}  // namespace okabe_ito

/// The i-th colour of a cycle for data series (black and yellow left out: black is kept for
/// references, yellow is too pale on white). Cycles with period 6.
Color SeriesColor(int i);

/// Linear blend: t = 0 gives `a`, t = 1 gives `b` (t clamped to [0, 1]).
Color Mix(const Color& a, const Color& b, double t);

}  // namespace magcal::report
