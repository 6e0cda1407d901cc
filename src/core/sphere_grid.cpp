#include "magcal/core/sphere_grid.h"

#include <algorithm>
#include <cmath>

#include "magcal/core/angles.h"

namespace magcal {

int EqualAreaCell(const Eigen::Vector3d& v, int num_lon, int num_lat) {
  const double n = v.norm();
  if (!std::isfinite(n) || n == 0.0) return -1;
  const double sin_lat = std::clamp(v.z() / n, -1.0, 1.0);
  const double lon = std::atan2(v.y(), v.x());
  // floor() of the exact edges (z = 1, lon = π) lands one past the last cell: clamp.
  const int sector =
      std::clamp(static_cast<int>(std::floor((lon + kPi) / kTwoPi * num_lon)), 0, num_lon - 1);
  const int band =
      std::clamp(static_cast<int>(std::floor((sin_lat + 1.0) / 2.0 * num_lat)), 0, num_lat - 1);
  return band * num_lon + sector;
}

}  // namespace magcal
