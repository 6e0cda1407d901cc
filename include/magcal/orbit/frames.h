#pragma once
// Earth orientation for SGP4 output: Greenwich mean sidereal time (IAU-82) and the rotation from
// TEME (true equator, mean equinox: SGP4's output frame) to ECEF (Earth-fixed, ITRF-like).
//
// TEME -> PEF (pseudo Earth-fixed) is a rotation about z by GMST (Vallado, Crawford, Hujsak &
// Kelso, AIAA 2006-6753, sec. "TEME"; Vallado, "Fundamentals of Astrodynamics and Applications",
// 4th ed., eq. 3-90); PEF -> ITRF applies polar motion (xp, yp), zero unless given.
// Time: UT1 as a split Julian date; magcal uses UTC for UT1 (|UT1 - UTC| < 0.9 s, about 0.4 km
// of Earth rotation at the equator).

#include <Eigen/Core>

#include "magcal/core/time.h"

namespace magcal::orbit {

/// Earth's rotation rate (rad/s) used for the TEME -> ECEF velocity transformation
/// (Vallado 2013, value for the IAU-82 / TEME convention, lod = 0).
constexpr double kEarthRotationRate_rad_s = 7.29211514670698e-5;

/// Polar motion angles (rad) from IERS bulletins; zero by default (an error of up to ~15 m).
struct PolarMotion {
  double xp_rad = 0.0;
  double yp_rad = 0.0;
};

/// Greenwich mean sidereal time (rad, in [0, 2 pi)) from the IAU-82 expression (Vallado,
/// "Fundamentals", eq. 3-47; the gstime routine of Vallado et al. 2006):
///   GMST(s) = 67310.54841 + (876600 h + 8640184.812866) T + 0.093104 T^2 - 6.2e-6 T^3,
/// T = (JD_UT1 - 2451545.0) / 36525.
double GmstRad(const JulianDate& ut1);

/// Rotation matrix M with r_ecef = M * r_teme: polar motion W^T(xp, yp) times R3(GMST).
Eigen::Matrix3d EcefFromTeme(const JulianDate& ut1, const PolarMotion& polar = {});

/// Position and velocity TEME -> ECEF: r_ecef = M r_teme, v_ecef = W^T (R3 v_teme - w x r_pef),
/// w = (0, 0, kEarthRotationRate_rad_s * (1 - lod_s / 86400)).
void TemeToEcef(const JulianDate& ut1, const Eigen::Vector3d& r_teme_km,
                const Eigen::Vector3d& v_teme_km_s, Eigen::Vector3d* r_ecef_km,
                Eigen::Vector3d* v_ecef_km_s, const PolarMotion& polar = {}, double lod_s = 0.0);

/// Inverse of TemeToEcef.
void EcefToTeme(const JulianDate& ut1, const Eigen::Vector3d& r_ecef_km,
                const Eigen::Vector3d& v_ecef_km_s, Eigen::Vector3d* r_teme_km,
                Eigen::Vector3d* v_teme_km_s, const PolarMotion& polar = {}, double lod_s = 0.0);

}  // namespace magcal::orbit
