#include "magcal/report/coverage.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "magcal/core/error.h"
#include "magcal/core/sphere_grid.h"

namespace magcal::report {

SphereCoverage::SphereCoverage(int num_lon, int num_lat) : num_lon_(num_lon), num_lat_(num_lat) {
  if (num_lon < 1 || num_lat < 1)
    throw std::invalid_argument("coverage grid needs at least one cell");
  counts_.assign(static_cast<std::size_t>(num_lon) * num_lat, 0);
}

void SphereCoverage::Direction(const Eigen::Vector3d& v, double* lon_rad, double* lat_rad) {
  const double n = v.norm();
  *lon_rad = std::atan2(v.y(), v.x());
  *lat_rad = std::asin(std::clamp(v.z() / n, -1.0, 1.0));
}

void SphereCoverage::Add(const Eigen::Ref<const Eigen::Matrix3Xd>& v) {
  for (Eigen::Index k = 0; k < v.cols(); ++k) {
    const int cell = EqualAreaCell(v.col(k), num_lon_, num_lat_);
    if (cell < 0) continue;
    ++counts_[static_cast<std::size_t>(cell)];
    ++total_;
  }
}

int SphereCoverage::occupied_cells() const {
  return static_cast<int>(
      std::count_if(counts_.begin(), counts_.end(), [](long c) { return c > 0; }));
}

}  // namespace magcal::report
