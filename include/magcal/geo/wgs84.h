#pragma once
// The WGS84 ellipsoid: geodetic <-> Earth-centred Earth-fixed (ECEF) coordinates, geodetic <->
// geocentric spherical coordinates, and the rotation between the geodetic and geocentric
// north-east-down (NED) frames.
//
// Units: lengths in km, angles in rad. ECEF: x towards (lat 0, lon 0), z towards the north pole.
// Sources: NIMA TR8350.2 (3rd ed., 2000), "Department of Defense World Geodetic System 1984", for
// the defining constants; H. Vermeille, "An analytical method to transform geocentric into
// geodetic coordinates", J. Geodesy 85:105-117 (2011), for the closed-form inverse.

#include <Eigen/Core>

namespace magcal::geo {

/// Semi-major axis a (km), defining constant of WGS84.
constexpr double kWgs84A_km = 6378.137;
/// Inverse flattening 1/f (dimensionless), defining constant of WGS84.
constexpr double kWgs84InverseFlattening = 298.257223563;
/// Flattening f = (a - b) / a.
constexpr double kWgs84F = 1.0 / kWgs84InverseFlattening;
/// Semi-minor (polar) axis b = a (1 - f) (km); 6356.7523142 km in NIMA TR8350.2 Table 3.3.
constexpr double kWgs84B_km = kWgs84A_km * (1.0 - kWgs84F);
/// First eccentricity squared e^2 = f (2 - f); 6.69437999014e-3 in NIMA TR8350.2 Table 3.3.
constexpr double kWgs84E2 = kWgs84F * (2.0 - kWgs84F);

/// A point in geodetic coordinates on WGS84.
struct Geodetic {
  double lat_rad = 0.0;    ///< geodetic latitude (rad), in [-pi/2, pi/2]
  double lon_rad = 0.0;    ///< longitude (rad), east positive; any finite value
  double height_km = 0.0;  ///< height above the ellipsoid along its normal (km)
};

/// A point in geocentric spherical coordinates (the frame of spherical-harmonic field models).
struct GeocentricSpherical {
  double radius_km = 0.0;  ///< distance from the Earth's centre (km), >= 0
  double lat_rad = 0.0;    ///< geocentric latitude (rad), in [-pi/2, pi/2]
  double lon_rad = 0.0;    ///< longitude (rad), east positive (same as the geodetic longitude)
};

/// Prime-vertical radius of curvature N(lat) = a / sqrt(1 - e^2 sin^2 lat) (km).
double PrimeVerticalRadius_km(double lat_rad);

/// Geodetic -> ECEF position (km). Exact (closed form).
Eigen::Vector3d GeodeticToEcef(const Geodetic& p);

/// ECEF position (km) -> geodetic coordinates. Closed-form solution of Vermeille (2011), valid
/// everywhere including the poles, the equatorial plane and the region near the centre (inside
/// the evolute, where the ellipsoid point closest to r is returned; the geodetic coordinates are
/// not unique there). Accuracy: the round trip ECEF -> geodetic -> ECEF reproduces r to better
/// than 1e-9 km for |r| up to 1e5 km (tested). On the polar axis the longitude is
/// atan2(y, x) (0 when x = y = 0).
Geodetic EcefToGeodetic(const Eigen::Vector3d& r_ecef_km);

/// Geodetic -> geocentric spherical coordinates (radius km, geocentric latitude rad, longitude).
GeocentricSpherical GeodeticToGeocentric(const Geodetic& p);

/// ECEF position (km) -> geocentric spherical coordinates. At the centre, radius 0 and lat 0.
GeocentricSpherical EcefToGeocentric(const Eigen::Vector3d& r_ecef_km);
/// Geocentric spherical coordinates -> ECEF position (km).
Eigen::Vector3d GeocentricToEcef(const GeocentricSpherical& p);

/// Rotation matrix R_ecef_from_ned whose columns are the unit north, east and down vectors (in
/// ECEF components) of the local NED frame whose "down" makes the angle lat_rad with the
/// equatorial plane. For the geodetic frame pass the geodetic latitude; for the geocentric
/// frame the geocentric latitude. v_ecef = R * v_ned.
Eigen::Matrix3d EcefFromNed(double lat_rad, double lon_rad);

/// The angle psi = lat_geodetic - lat_geocentric (rad) by which the geodetic NED frame is turned
/// about the common east axis relative to the geocentric NED frame at a point.
inline double GeodeticMinusGeocentricLatitude_rad(const Geodetic& p) {
  return p.lat_rad - GeodeticToGeocentric(p).lat_rad;
}

/// Rotates a vector given in the geocentric NED frame into the geodetic NED frame, psi = geodetic
/// latitude - geocentric latitude (rad) (WMM2025 Technical Report, eq. 17):
///     X = X' cos psi + Z' sin psi,   Y = Y',   Z = -X' sin psi + Z' cos psi.
inline Eigen::Vector3d GeocentricNedToGeodeticNed(const Eigen::Vector3d& v_ned_geocentric,
                                                  double psi_rad);
/// The inverse rotation: geodetic NED -> geocentric NED.
inline Eigen::Vector3d GeodeticNedToGeocentricNed(const Eigen::Vector3d& v_ned_geodetic,
                                                  double psi_rad);

}  // namespace magcal::geo

#include <cmath>

namespace magcal::geo {
inline Eigen::Vector3d GeocentricNedToGeodeticNed(const Eigen::Vector3d& v, double psi_rad) {
  const double c = std::cos(psi_rad), s = std::sin(psi_rad);
  return {c * v.x() + s * v.z(), v.y(), -s * v.x() + c * v.z()};
}
inline Eigen::Vector3d GeodeticNedToGeocentricNed(const Eigen::Vector3d& v, double psi_rad) {
  const double c = std::cos(psi_rad), s = std::sin(psi_rad);
  return {c * v.x() - s * v.z(), v.y(), s * v.x() + c * v.z()};
}
}  // namespace magcal::geo
