#include "magcal/report/image_stats.h"

#include <cairo.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <unordered_map>

#include "magcal/core/error.h"

namespace magcal::report {

ImageStats ReadPngStats(const std::string& path) {
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create_from_png(path.c_str()), &cairo_surface_destroy);
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw InputError(std::string("cannot read PNG: ") + cairo_status_to_string(status), path);
  }
  cairo_surface_flush(surface.get());
  ImageStats stats;
  stats.width_px = cairo_image_surface_get_width(surface.get());
  stats.height_px = cairo_image_surface_get_height(surface.get());
  const int stride = cairo_image_surface_get_stride(surface.get());
  const unsigned char* data = cairo_image_surface_get_data(surface.get());
  const cairo_format_t format = cairo_image_surface_get_format(surface.get());
  if (data == nullptr || (format != CAIRO_FORMAT_RGB24 && format != CAIRO_FORMAT_ARGB32)) {
    throw InputError("unsupported PNG pixel format", path);
  }
  std::unordered_map<std::uint32_t, std::int64_t> counts;
  for (int y = 0; y < stats.height_px; ++y) {
    const unsigned char* row = data + static_cast<std::ptrdiff_t>(y) * stride;
    for (int x = 0; x < stats.width_px; ++x) {
      std::uint32_t pixel;
      std::memcpy(&pixel, row + 4 * x, 4);
      if (format == CAIRO_FORMAT_RGB24) pixel &= 0x00FFFFFFu;  // the top byte is unused
      ++counts[pixel];
    }
  }
  stats.distinct_colors = static_cast<std::int64_t>(counts.size());
  std::int64_t most = 0;
  for (const auto& [pixel, n] : counts) {
    if (n > most) {
      most = n;
      stats.background_rgb = pixel & 0x00FFFFFFu;  // cairo keeps 0xAARRGGBB in native order
    }
  }
  stats.non_background_pixels = static_cast<std::int64_t>(stats.width_px) * stats.height_px - most;
  return stats;
}

}  // namespace magcal::report
