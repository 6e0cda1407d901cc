#include "magcal/report/coverage.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"

namespace magcal::report {

SphereCoverage::SphereCoverage(int num_lon, int num_lat) : num_lon_(num_lon), num_lat_(num_lat) {
  if (num_lon < 1 || num_lat < 1) throw InputError("coverage grid needs at least one cell");
  counts_.assign(static_cast<std::size_t>(num_lon) * num_lat, 0);
}

void SphereCoverage::Direction(const Eigen::Vector3d& v, double* lon_rad, double* lat_rad) {
  const double n = v.norm();
  *lon_rad = std::atan2(v.y(), v.x());
  *lat_rad = std::asin(std::clamp(v.z() / n, -1.0, 1.0));
}

void SphereCoverage::Add(const Eigen::Ref<const Eigen::Matrix3Xd>& v) {
  for (Eigen::Index k = 0; k < v.cols(); ++k) {
    const Eigen::Vector3d col = v.col(k);
    const double n = col.norm();
    if (!std::isfinite(n) || n == 0.0) continue;
    const double lon = std::atan2(col.y(), col.x());
    const double sin_lat = std::clamp(col.z() / n, -1.0, 1.0);
    const int i = std::clamp(static_cast<int>(std::floor((lon + kPi) / (2 * kPi) * num_lon_)), 0,
                             num_lon_ - 1);
    const int j =
        std::clamp(static_cast<int>(std::floor((sin_lat + 1.0) / 2.0 * num_lat_)), 0, num_lat_ - 1);
    ++counts_[static_cast<std::size_t>(j * num_lon_ + i)];
    ++total_;
  }
}

int SphereCoverage::occupied_cells() const {
  return static_cast<int>(
      std::count_if(counts_.begin(), counts_.end(), [](long c) { return c > 0; }));
}

}  // namespace magcal::report
