// GMST and TEME <-> ECEF against published values; frame round trips; the velocity
// transformation against finite differences of SGP4 positions.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "magcal/core/time.h"
#include "magcal/geo/wgs84.h"
#include "magcal/orbit/frames.h"
#include "magcal/orbit/sgp4.h"

namespace magcal::orbit {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kArcsec = kDeg / 3600.0;

// Vanguard 1, the first case of the SGP4 verification set (Vallado et al. 2006).
const char* kVanguard1 = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
const char* kVanguard2 = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";

TEST(Gmst, ValladoExample3_5) {
  // Vallado, "Fundamentals of Astrodynamics and Applications", Example 3-5: 1992 August 20,
  // 12:14 UT1 -> GMST = 152.578787886 deg (the book's value carries its own ~4e-8 deg rounding).
  const JulianDate ut1{
      2433281.5 + static_cast<double>(DaysFromCivil(1992, 8, 20) - DaysFromCivil(1950, 1, 1)) + 1.0,
      (12.0 * 60.0 + 14.0) / 1440.0};
  ASSERT_DOUBLE_EQ(ut1.day, 2448854.5);
  EXPECT_NEAR(GmstRad(ut1) / kDeg, 152.578787886, 1e-7);
}

TEST(Gmst, J2000AndRange) {
  // At JD 2451545.0 UT1 (T = 0) the IAU-82 series gives 67310.54841 s = 280.46061837504 deg.
  EXPECT_NEAR(GmstRad(JulianDate{2451545.0, 0.0}) / kDeg, 67310.54841 / 240.0, 1e-10);
  // One solar day later, GMST has advanced by 360.98564736629 deg (mod 360) to first order.
  const double g0 = GmstRad(JulianDate{2451545.0, 0.0});
  const double g1 = GmstRad(JulianDate{2451546.0, 0.0});
  EXPECT_NEAR(std::remainder(g1 - g0 - 0.98564736629 * kDeg, 2.0 * std::numbers::pi), 0.0, 1e-9);
  for (double f = 0.0; f < 1.0; f += 0.05) {
    const double g = GmstRad(JulianDate{2460000.5, f});
    EXPECT_GE(g, 0.0);
    EXPECT_LT(g, 2.0 * std::numbers::pi);
  }
}

TEST(TemeToEcef, ValladoExample3_15) {
  // Vallado, "Fundamentals" (4th ed.) Example 3-15 / the TEME example of Vallado et al. 2006:
  // 2004 April 6, 07:51:28.386009 UTC, dUT1 = -0.4399619 s, xp = -0.140682", yp = 0.333309",
  // LOD = 0.0015563 s. The published vectors were produced through the full IAU-76/FK5 chain; they
  // agree with GMST-only TEME -> PEF to 1e-9 rad of Earth rotation (1e-5 km here).
  const double unix_utc = ParseIso8601Utc("2004-04-06T07:51:28.386009Z");
  const JulianDate ut1 = JulianDateFromUnix(unix_utc - 0.4399619);
  const Eigen::Vector3d r_teme(5094.18016210, 6127.64465950, 6380.34453270);
  const Eigen::Vector3d v_teme(-4.746131487, 0.785818041, 5.531931288);

  Eigen::Vector3d r_pef, v_pef;
  TemeToEcef(ut1, r_teme, v_teme, &r_pef, &v_pef);
  EXPECT_NEAR(r_pef.x(), -1033.47503130, 1e-5);
  EXPECT_NEAR(r_pef.y(), 7901.30558560, 1e-5);
  EXPECT_NEAR(r_pef.z(), 6380.34453270, 1e-8);  // a rotation about z leaves z alone

  Eigen::Vector3d r_itrf, v_itrf;
  TemeToEcef(ut1, r_teme, v_teme, &r_itrf, &v_itrf,
             PolarMotion{-0.140682 * kArcsec, 0.333309 * kArcsec}, 0.0015563);
  EXPECT_NEAR(r_itrf.x(), -1033.4793830, 1e-5);
  EXPECT_NEAR(r_itrf.y(), 7901.2952754, 1e-5);
  EXPECT_NEAR(r_itrf.z(), 6380.3565958, 1e-6);
  EXPECT_NEAR(v_itrf.x(), -3.225636520, 1e-8);
  EXPECT_NEAR(v_itrf.y(), -2.872451450, 1e-8);
  EXPECT_NEAR(v_itrf.z(), 5.531924446, 1e-8);
}

TEST(TemeToEcef, MatrixIsARotationAndRoundTrips) {
  const JulianDate ut1 = JulianDateFromUnix(ParseIso8601Utc("2025-03-14T15:09:26.535Z"));
  const PolarMotion pm{0.2 * kArcsec, 0.35 * kArcsec};
  const Eigen::Matrix3d m = EcefFromTeme(ut1, pm);
  EXPECT_LT((m * m.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_NEAR(m.determinant(), 1.0, 1e-15);
  const Eigen::Vector3d r(-2000.0, 6500.0, 1200.0), v(-6.5, -1.9, 3.1);
  Eigen::Vector3d re, ve, rt, vt;
  TemeToEcef(ut1, r, v, &re, &ve, pm, 0.001);
  EXPECT_LT((re - m * r).norm(), 1e-9);
  EcefToTeme(ut1, re, ve, &rt, &vt, pm, 0.001);
  EXPECT_LT((rt - r).norm(), 1e-9);
  EXPECT_LT((vt - v).norm(), 1e-12);
}

TEST(TemeToEcef, VelocityIsTheDerivativeOfEcefPosition) {
  // Independent truth: central differences of r_ecef(t) = M(t) r_teme(t). SGP4's own velocity is
  // not exactly the derivative of its position (short-period terms, ~1e-3 km/s), so the test
  // compares what the frame change adds: v_ecef - d(r_ecef)/dt must equal M (v_teme -
  // d(r_teme)/dt), which holds only if the Earth-rotation term is right.
  const Sgp4 sgp4(Tle::Parse(kVanguard1, kVanguard2));
  const double t0_unix = sgp4.tle().epoch_unix_s + 3600.0;
  const double h = 0.5;  // s
  const JulianDate jd0 = JulianDateFromUnix(t0_unix);
  const JulianDate jdp = JulianDateFromUnix(t0_unix + h), jdm = JulianDateFromUnix(t0_unix - h);
  const Eigen::Vector3d rp = sgp4.PropagateJulian(jdp).r_teme_km;
  const Eigen::Vector3d rm = sgp4.PropagateJulian(jdm).r_teme_km;
  const Eigen::Vector3d fd_teme = (rp - rm) / (2.0 * h);
  const Eigen::Vector3d fd_ecef = (EcefFromTeme(jdp) * rp - EcefFromTeme(jdm) * rm) / (2.0 * h);
  const Sgp4Result s = sgp4.PropagateJulian(jd0);
  Eigen::Vector3d r_ecef, v_ecef;
  TemeToEcef(jd0, s.r_teme_km, s.v_teme_km_s, &r_ecef, &v_ecef);
  const Eigen::Vector3d expect = EcefFromTeme(jd0) * (s.v_teme_km_s - fd_teme);
  // Central-difference truncation at h = 0.5 s: (third derivative) h^2 / 6 ~ 1e-8 km/s here.
  EXPECT_LT((v_ecef - fd_ecef - expect).norm(), 2e-7)
      << (v_ecef - fd_ecef).transpose() << " vs " << expect.transpose();
  // And the Earth-rotation term matters: omitting it is off by ~0.5 km/s.
  EXPECT_GT((EcefFromTeme(jd0) * s.v_teme_km_s - fd_ecef - expect).norm(), 0.1);
}

TEST(Geodetic, EcefGeodeticEcefRoundTripAlongAnOrbit) {
  const Sgp4 sgp4(Tle::Parse(kVanguard1, kVanguard2));
  for (double t_min = 0.0; t_min <= 1440.0; t_min += 7.0) {
    const Sgp4Result s = sgp4.Propagate(t_min);
    ASSERT_TRUE(s.ok());
    const JulianDate jd{sgp4.tle().epoch_jd.day, sgp4.tle().epoch_jd.fraction + t_min / 1440.0};
    const Eigen::Vector3d r_ecef = EcefFromTeme(jd) * s.r_teme_km;
    const geo::Geodetic g = geo::EcefToGeodetic(r_ecef);
    EXPECT_LT((geo::GeodeticToEcef(g) - r_ecef).norm(), 1e-9) << "t=" << t_min;
    // Vanguard 1's orbit: perigee about 650 km, apogee about 3900 km above the ellipsoid.
    EXPECT_GT(g.height_km, 550.0);
    EXPECT_LT(g.height_km, 4100.0);
    EXPECT_LE(std::abs(g.lat_rad), 34.3 * kDeg + 0.2 * kDeg);  // |lat| <~ inclination
  }
}

}  // namespace
}  // namespace magcal::orbit
