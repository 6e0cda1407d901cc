#pragma once
// The geomagnetic elements at a point: the NED vector, H, F, D, I and their secular variation.

#include <Eigen/Core>

namespace magcal::field {

/// The field and its rate of change in a local north-east-down frame (geodetic or geocentric,
/// as the evaluating call says). Angles in rad (convert to degrees at the edges).
struct FieldElements {
  double x_nT = 0.0;             ///< north component X (nT)
  double y_nT = 0.0;             ///< east component Y (nT)
  double z_nT = 0.0;             ///< down component Z (nT)
  double h_nT = 0.0;             ///< horizontal intensity H = sqrt(X^2 + Y^2) (nT)
  double f_nT = 0.0;             ///< total intensity F = sqrt(X^2 + Y^2 + Z^2) (nT)
  double declination_rad = 0.0;  ///< D = atan2(Y, X), east of north (rad); 0 where H = 0
  double inclination_rad = 0.0;  ///< I = atan2(Z, H), positive down (rad)

  double xdot_nT_per_yr = 0.0;              ///< dX/dt (nT/yr)
  double ydot_nT_per_yr = 0.0;              ///< dY/dt (nT/yr)
  double zdot_nT_per_yr = 0.0;              ///< dZ/dt (nT/yr)
  double hdot_nT_per_yr = 0.0;              ///< dH/dt (nT/yr); NaN where H = 0
  double fdot_nT_per_yr = 0.0;              ///< dF/dt (nT/yr); NaN where F = 0
  double declination_dot_rad_per_yr = 0.0;  ///< dD/dt (rad/yr); NaN where H = 0
  double inclination_dot_rad_per_yr = 0.0;  ///< dI/dt (rad/yr); NaN where F = 0

  Eigen::Vector3d b_ned_nT() const { return {x_nT, y_nT, z_nT}; }
  Eigen::Vector3d bdot_ned_nT_per_yr() const {
    return {xdot_nT_per_yr, ydot_nT_per_yr, zdot_nT_per_yr};
  }
};

/// The elements of a field vector b (NED, nT) and its rate bdot (NED, nT/yr). The rates of H, F,
/// D, I are the time derivatives of their definitions (WMM2025 Technical Report, section 1.2):
/// Hdot = (X Xdot + Y Ydot)/H, Fdot = (X Xdot + Y Ydot + Z Zdot)/F, Ddot = (X Ydot - Y Xdot)/H^2,
/// Idot = (H Zdot - Z Hdot)/F^2.
FieldElements ElementsFromNed(const Eigen::Vector3d& b_ned_nT,
                              const Eigen::Vector3d& bdot_ned_nT_per_yr);

/// Grid variation (rad) for polar navigation (WMM2025 Technical Report, section 1.2): D - lon
/// north of 55 deg, D + lon south of -55 deg, wrapped to (-pi, pi]; NaN elsewhere. Geodetic
/// latitude and longitude in rad.
double GridVariation_rad(double lat_rad, double lon_rad, double declination_rad);

}  // namespace magcal::field
