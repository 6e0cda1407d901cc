#include "magcal/geo/wgs84.h"

#include <algorithm>
#include <cmath>

namespace magcal::geo {

double PrimeVerticalRadius_km(double lat_rad) {
  const double s = std::sin(lat_rad);
  return kWgs84A_km / std::sqrt(1.0 - kWgs84E2 * s * s);
}

Eigen::Vector3d GeodeticToEcef(const Geodetic& p) {
  const double sphi = std::sin(p.lat_rad), cphi = std::cos(p.lat_rad);
  const double n_km = kWgs84A_km / std::sqrt(1.0 - kWgs84E2 * sphi * sphi);
  const double rho_km = (n_km + p.height_km) * cphi;
  return {rho_km * std::cos(p.lon_rad), rho_km * std::sin(p.lon_rad),
          (n_km * (1.0 - kWgs84E2) + p.height_km) * sphi};
}

Geodetic EcefToGeodetic(const Eigen::Vector3d& r_ecef_km) {
  // Vermeille (2011), J. Geodesy 85:105-117, sections 2-3: with p = rho^2/a^2,
  // q = (1 - e^2) z^2 / a^2, r = (p + q - e^4)/6, the geodetic solution follows from the largest
  // real root u of a resolvent cubic, then k = sqrt(u + v + w^2) - w, D = k rho / (k + e^2),
  // lat = atan2(z, D), h = (k + e^2 - 1)/k * sqrt(D^2 + z^2). Inside the evolute (the region
  // within ~43 km of the centre) the cubic has three real roots and the trigonometric form is
  // used; on the equatorial plane inside the evolute the nearest ellipsoid points are off the
  // equator and are found directly.
  const double a = kWgs84A_km, e2 = kWgs84E2, e4 = e2 * e2;
  const double x = r_ecef_km.x(), y = r_ecef_km.y(), z = r_ecef_km.z();
  const double rho = std::hypot(x, y);
  Geodetic out;
  out.lon_rad = std::atan2(y, x);
  const double p = (rho / a) * (rho / a);
  const double q = (1.0 - e2) * (z / a) * (z / a);
  const double r = (p + q - e4) / 6.0;

  if (q == 0.0 && r <= 0.0) {
    // On the equatorial plane, rho <= a e^2: the point lies on the normals of the ellipsoid
    // points at latitude +-phi with rho = e^2 N(phi) cos(phi), i.e.
    // cos^2(phi) = rho^2 (1 - e^2) / (e^2 (e^2 a^2 - rho^2)); the height is -N (1 - e^2).
    const double c2 = std::min(1.0, rho * rho * (1.0 - e2) / (e2 * (e2 * a * a - rho * rho)));
    double lat = std::acos(std::sqrt(c2));
    if (std::signbit(z)) lat = -lat;
    out.lat_rad = lat;
    out.height_km = -PrimeVerticalRadius_km(lat) * (1.0 - e2);
    return out;
  }

  const double s_term = e4 * p * q / 4.0;  // r^3 s in Vermeille's notation
  const double r2 = r * r, r3 = r2 * r;
  const double disc = s_term * (s_term + 2.0 * r3);
  double u;
  if (disc >= 0.0) {
    // One real root (outside the evolute): Cardano, with the sign chosen to avoid cancellation.
    double t3 = s_term + r3;
    t3 += std::copysign(std::sqrt(disc), t3);
    const double t = std::cbrt(t3);
    u = r + t + (t != 0.0 ? r2 / t : 0.0);
  } else {
    // Three real roots (inside the evolute, r < 0): the largest, r + 2|r| cos(alpha/3).
    const double alpha = std::atan2(std::sqrt(-disc), s_term + r3);
    u = r - 2.0 * r * std::cos(alpha / 3.0);
  }
  const double v = std::sqrt(u * u + e4 * q);
  // u + v, computed without cancellation when u < 0.
  const double uv = u < 0.0 ? e4 * q / (v - u) : u + v;
  const double w = std::max(0.0, e2 * (uv - q) / (2.0 * v));
  const double k = uv / (std::sqrt(uv + w * w) + w);  // = sqrt(uv + w^2) - w
  const double d = k * rho / (k + e2);
  const double dz = std::hypot(d, z);
  out.lat_rad = std::atan2(z, d);
  out.height_km = (k + e2 - 1.0) / k * dz;
  return out;
}

GeocentricSpherical GeodeticToGeocentric(const Geodetic& p) {
  const double sphi = std::sin(p.lat_rad), cphi = std::cos(p.lat_rad);
  const double n_km = kWgs84A_km / std::sqrt(1.0 - kWgs84E2 * sphi * sphi);
  const double rho_km = (n_km + p.height_km) * cphi;
  const double z_km = (n_km * (1.0 - kWgs84E2) + p.height_km) * sphi;
  GeocentricSpherical out;
  out.radius_km = std::hypot(rho_km, z_km);
  out.lat_rad = std::atan2(z_km, rho_km);
  out.lon_rad = p.lon_rad;
  return out;
}

GeocentricSpherical EcefToGeocentric(const Eigen::Vector3d& r_ecef_km) {
  GeocentricSpherical out;
  const double rho = std::hypot(r_ecef_km.x(), r_ecef_km.y());
  out.radius_km = std::hypot(rho, r_ecef_km.z());
  out.lat_rad = std::atan2(r_ecef_km.z(), rho);
  out.lon_rad = std::atan2(r_ecef_km.y(), r_ecef_km.x());
  return out;
}

Eigen::Vector3d GeocentricToEcef(const GeocentricSpherical& p) {
  const double rho = p.radius_km * std::cos(p.lat_rad);
  return {rho * std::cos(p.lon_rad), rho * std::sin(p.lon_rad), p.radius_km * std::sin(p.lat_rad)};
}

Eigen::Matrix3d EcefFromNed(double lat_rad, double lon_rad) {
  const double sphi = std::sin(lat_rad), cphi = std::cos(lat_rad);
  const double slam = std::sin(lon_rad), clam = std::cos(lon_rad);
  Eigen::Matrix3d m;
  // Columns: north, east, down.
  m << -sphi * clam, -slam, -cphi * clam,  //
      -sphi * slam, clam, -cphi * slam,    //
      cphi, 0.0, -sphi;
  return m;
}

}  // namespace magcal::geo
