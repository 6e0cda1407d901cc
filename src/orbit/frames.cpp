// GMST (IAU-82) and TEME <-> ECEF (Vallado et al. 2006, AIAA 2006-6753; Vallado, "Fundamentals
// of Astrodynamics and Applications", eqs. 3-47 and 3-90, polar motion matrix of eq. 3-77).
#include "magcal/orbit/frames.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "magcal/core/angles.h"
#include "magcal/core/time.h"

namespace magcal::orbit {
namespace {

/// R3(theta)^T: rotation of coordinates about z by -theta; r_pef = R3(gmst) r_teme.
Eigen::Matrix3d Rot3(double theta_rad) {
  const double c = std::cos(theta_rad), s = std::sin(theta_rad);
  Eigen::Matrix3d m;
  m << c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0;
  return m;
}

/// W with r_pef = W r_itrf (Vallado eq. 3-77, IAU-76/FK5 form).
Eigen::Matrix3d PolarMatrix(const PolarMotion& p) {
  const double cx = std::cos(p.xp_rad), sx = std::sin(p.xp_rad);
  const double cy = std::cos(p.yp_rad), sy = std::sin(p.yp_rad);
  Eigen::Matrix3d w;
  w << cx, 0.0, -sx, sx * sy, cy, cx * sy, sx * cy, -sy, cx * cy;
  return w;
}

}  // namespace

double GmstRad(const JulianDate& ut1) {
  const double tut1 = ((ut1.day - 2451545.0) + ut1.fraction) / 36525.0;
  // Seconds of time; 1 s of time = 1/240 degree.
  double gmst_s = -6.2e-6 * tut1 * tut1 * tut1 + 0.093104 * tut1 * tut1 +
                  (876600.0 * 3600.0 + 8640184.812866) * tut1 + 67310.54841;
  double gmst = std::fmod(gmst_s * kRadPerDeg / 240.0, kTwoPi);
  if (gmst < 0.0) gmst += kTwoPi;
  return gmst;
}

Eigen::Matrix3d EcefFromTeme(const JulianDate& ut1, const PolarMotion& polar) {
  return PolarMatrix(polar).transpose() * Rot3(GmstRad(ut1));
}

void TemeToEcef(const JulianDate& ut1, const Eigen::Vector3d& r_teme_km,
                const Eigen::Vector3d& v_teme_km_s, Eigen::Vector3d* r_ecef_km,
                Eigen::Vector3d* v_ecef_km_s, const PolarMotion& polar, double lod_s) {
  const Eigen::Matrix3d st = Rot3(GmstRad(ut1));
  const Eigen::Matrix3d wt = PolarMatrix(polar).transpose();
  const Eigen::Vector3d omega(0.0, 0.0, kEarthRotationRate_rad_s * (1.0 - lod_s / kSecondsPerDay));
  const Eigen::Vector3d r_pef = st * r_teme_km;
  const Eigen::Vector3d v_pef = st * v_teme_km_s - omega.cross(r_pef);
  if (r_ecef_km) *r_ecef_km = wt * r_pef;
  if (v_ecef_km_s) *v_ecef_km_s = wt * v_pef;
}

void EcefToTeme(const JulianDate& ut1, const Eigen::Vector3d& r_ecef_km,
                const Eigen::Vector3d& v_ecef_km_s, Eigen::Vector3d* r_teme_km,
                Eigen::Vector3d* v_teme_km_s, const PolarMotion& polar, double lod_s) {
  const Eigen::Matrix3d st = Rot3(GmstRad(ut1));
  const Eigen::Matrix3d w = PolarMatrix(polar);
  const Eigen::Vector3d omega(0.0, 0.0, kEarthRotationRate_rad_s * (1.0 - lod_s / kSecondsPerDay));
  const Eigen::Vector3d r_pef = w * r_ecef_km;
  const Eigen::Vector3d v_pef = w * v_ecef_km_s;
  if (r_teme_km) *r_teme_km = st.transpose() * r_pef;
  if (v_teme_km_s) *v_teme_km_s = st.transpose() * (v_pef + omega.cross(r_pef));
}

}  // namespace magcal::orbit
