#pragma once
// The equal-area grid of directions on the sphere that coverage is counted on (the fit's
// coverage diagnostic and the report's coverage map): longitude sectors of equal width and
// latitude bands of equal width in z = sin(latitude), the cells of Lambert's cylindrical
// equal-area projection (equal area by Archimedes' hat-box theorem), so every cell spans the
// same solid angle, 4π / (num_lon · num_lat) sr.

#include <Eigen/Core>

namespace magcal {

/// The cell (0 .. num_lon·num_lat − 1, row-major from the south-west: band · num_lon + sector)
/// of the direction of `v` (any unit, any frame; longitude atan2(y, x) from −180°, latitude
/// asin(z / |v|)); −1 for a zero or non-finite vector. num_lon, num_lat >= 1.
int EqualAreaCell(const Eigen::Vector3d& v, int num_lon, int num_lat);

}  // namespace magcal
