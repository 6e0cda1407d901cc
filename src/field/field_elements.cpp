#include "magcal/field/field_elements.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "magcal/core/angles.h"

namespace magcal::field {

FieldElements ElementsFromNed(const Eigen::Vector3d& b, const Eigen::Vector3d& bdot) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  FieldElements e;
  e.x_nT = b.x();
  e.y_nT = b.y();
  e.z_nT = b.z();
  e.h_nT = std::hypot(b.x(), b.y());
  e.f_nT = std::hypot(e.h_nT, b.z());
  e.declination_rad = std::atan2(b.y(), b.x());
  e.inclination_rad = std::atan2(b.z(), e.h_nT);
  e.xdot_nT_per_yr = bdot.x();
  e.ydot_nT_per_yr = bdot.y();
  e.zdot_nT_per_yr = bdot.z();
  const double h = e.h_nT, f = e.f_nT;
  e.hdot_nT_per_yr = h > 0.0 ? (b.x() * bdot.x() + b.y() * bdot.y()) / h : kNaN;
  e.fdot_nT_per_yr = f > 0.0 ? b.dot(bdot) / f : kNaN;
  e.declination_dot_rad_per_yr = h > 0.0 ? (b.x() * bdot.y() - b.y() * bdot.x()) / (h * h) : kNaN;
  e.inclination_dot_rad_per_yr =
      (h > 0.0 && f > 0.0) ? (h * bdot.z() - b.z() * e.hdot_nT_per_yr) / (f * f) : kNaN;
  return e;
}

double GridVariation_rad(double lat_rad, double lon_rad, double declination_rad) {
  constexpr double k55 = 55.0 * kRadPerDeg;
  double gv;
  if (lat_rad >= k55) {
    gv = declination_rad - lon_rad;
  } else if (lat_rad <= -k55) {
    gv = declination_rad + lon_rad;
  } else {
    return std::numeric_limits<double>::quiet_NaN();
  }
  gv = std::remainder(gv, kTwoPi);
  if (gv <= -kPi) gv += kTwoPi;
  return gv;
}

}  // namespace magcal::field
