#pragma once
// Direction coverage over the sphere on an equal-area grid: longitude bands of equal width and
// latitude bands of equal width in sin(latitude) (the cells of Lambert's cylindrical equal-area
// projection), so every cell spans the same solid angle, 4π / (num_lon · num_lat) sr.

#include <Eigen/Core>
#include <vector>

namespace magcal::report {

/// Directions are of vectors in the sensor frame: longitude atan2(y, x), latitude asin(z / |v|).
/// Thread-safety: Add() mutates; use one object per thread (merge the counts afterwards) or
/// guard it. Const members may be called concurrently.
class SphereCoverage {
 public:
  /// A grid of num_lon × num_lat cells (both >= 1; defaults give 288 cells of 0.0436 sr).
  explicit SphereCoverage(int num_lon = 24, int num_lat = 12);

  /// Counts the directions of the columns of `v` (any unit; zero or non-finite columns skipped).
  void Add(const Eigen::Ref<const Eigen::Matrix3Xd>& v);

  int num_lon() const { return num_lon_; }
  int num_lat() const { return num_lat_; }
  int num_cells() const { return num_lon_ * num_lat_; }
  /// Samples in the cell at longitude band i (from −180°) and latitude band j (from the south).
  long count(int i, int j) const { return counts_[static_cast<std::size_t>(j * num_lon_ + i)]; }
  long total() const { return total_; }
  /// Cells holding at least one sample.
  int occupied_cells() const;
  /// occupied_cells() / num_cells().
  double occupied_fraction() const { return static_cast<double>(occupied_cells()) / num_cells(); }

  /// Longitude (rad, in [−π, π]) and latitude (rad) of a vector (x, y, z).
  static void Direction(const Eigen::Vector3d& v, double* lon_rad, double* lat_rad);

 private:
  int num_lon_, num_lat_;
  std::vector<long> counts_;
  long total_ = 0;
};

}  // namespace magcal::report
