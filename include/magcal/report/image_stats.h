#pragma once
// What a rendered PNG contains, coarsely: for checking that a figure is not blank.

#include <cstdint>
#include <string>

namespace magcal::report {

struct ImageStats {
  int width_px = 0;
  int height_px = 0;
  /// Number of distinct RGB colours among all pixels.
  std::int64_t distinct_colors = 0;
  /// Pixels whose colour differs from the most common one (the background).
  std::int64_t non_background_pixels = 0;
  /// The most common colour (the background) as 0xRRGGBB.
  std::uint32_t background_rgb = 0;
  double non_background_fraction() const {
    const double n = static_cast<double>(width_px) * height_px;
    return n > 0 ? non_background_pixels / n : 0.0;
  }
};

/// Decodes a PNG file with Cairo. Throws InputError naming the path if it is not a readable PNG.
ImageStats ReadPngStats(const std::string& path);

}  // namespace magcal::report
