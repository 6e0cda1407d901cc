// Tests of the WGS84 geodesy: published constants and a published conversion, round trips at
// poles, equator, high altitude and the centre region, and the NED frame rotation.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <numbers>
#include <vector>

#include "magcal/geo/wgs84.h"

namespace magcal::geo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Wgs84, DerivedConstantsMatchNimaTr8350) {
  // NIMA TR8350.2 (3rd ed.), Table 3.3: b = 6356752.3142 m, e^2 = 6.69437999014e-3.
  EXPECT_NEAR(kWgs84B_km, 6356.7523142, 1e-7);
  EXPECT_NEAR(kWgs84E2, 6.69437999014e-3, 1e-14);
}

TEST(Wgs84, EverestMatchesGeographicLibExample) {
  // GeographicLib's example-Geocentric.cpp: lat 27.99, lon 86.93, h 8820 m -> X, Y, Z rounded
  // to the nearest km: 302 5636 2980.
  const Eigen::Vector3d r = GeodeticToEcef({27.99 * kDeg, 86.93 * kDeg, 8.820});
  EXPECT_EQ(std::floor(r.x() + 0.5), 302.0);
  EXPECT_EQ(std::floor(r.y() + 0.5), 5636.0);
  EXPECT_EQ(std::floor(r.z() + 0.5), 2980.0);
}

TEST(Wgs84, AxesOfTheEllipsoid) {
  const Eigen::Vector3d eq = GeodeticToEcef({0.0, 0.0, 0.0});
  EXPECT_NEAR((eq - Eigen::Vector3d(kWgs84A_km, 0, 0)).norm(), 0.0, 1e-12);
  const Eigen::Vector3d np = GeodeticToEcef({std::numbers::pi / 2, 0.3, 10.0});
  EXPECT_NEAR(np.z(), kWgs84B_km + 10.0, 1e-12);
  EXPECT_NEAR(std::hypot(np.x(), np.y()), 0.0, 1e-9);
  const Geodetic g = EcefToGeodetic({0.0, 0.0, -(kWgs84B_km + 500.0)});
  EXPECT_DOUBLE_EQ(g.lat_rad, -std::numbers::pi / 2);
  EXPECT_NEAR(g.height_km, 500.0, 1e-9);
  const Geodetic e = EcefToGeodetic({0.0, kWgs84A_km + 1.0, 0.0});
  EXPECT_DOUBLE_EQ(e.lat_rad, 0.0);
  EXPECT_NEAR(e.lon_rad, std::numbers::pi / 2, 1e-15);
  EXPECT_NEAR(e.height_km, 1.0, 1e-9);
}

TEST(Wgs84, GeodeticRoundTripEverywhereOutsideTheCentre) {
  const std::vector<double> heights_km = {-10.0, -1.0,   0.0,     0.001,   8.8,     400.0,
                                          650.0, 2000.0, 20200.0, 35786.0, 100000.0};
  int n = 0;
  for (double lat_deg = -90.0; lat_deg <= 90.0; lat_deg += 2.5) {
    for (double lon_deg = -180.0; lon_deg < 180.0; lon_deg += 17.0) {
      for (double h : heights_km) {
        const Geodetic g{lat_deg * kDeg, lon_deg * kDeg, h};
        const Eigen::Vector3d r = GeodeticToEcef(g);
        const Geodetic back = EcefToGeodetic(r);
        const Eigen::Vector3d r2 = GeodeticToEcef(back);
        ASSERT_LT((r2 - r).norm(), 1e-9) << lat_deg << " " << lon_deg << " " << h;
        ASSERT_NEAR(back.height_km, h, 1e-9) << lat_deg << " " << lon_deg << " " << h;
        // Latitude error as a distance along the meridian.
        ASSERT_LT(std::abs(back.lat_rad - g.lat_rad) * r.norm(), 1e-9) << lat_deg << " " << h;
        if (std::abs(lat_deg) < 90.0) {
          ASSERT_LT(std::abs(std::remainder(back.lon_rad - g.lon_rad, 2 * std::numbers::pi)) *
                        std::hypot(r.x(), r.y()),
                    1e-9);
        }
        ++n;
      }
    }
  }
  EXPECT_GT(n, 10000);
}

// Distance (km) from a meridian-plane point (rho, z) to the ellipsoid, by a dense search over the
// parametric latitude refined by golden-section search: an independent check of the nearest point.
double BruteForceDistanceToEllipsoid(double rho, double z) {
  const double a = kWgs84A_km, b = kWgs84B_km;
  auto dist = [&](double beta) {
    return std::hypot(a * std::cos(beta) - rho, b * std::sin(beta) - z);
  };
  double best = 1e300, best_beta = 0;
  const int n = 20000;
  for (int i = 0; i <= n; ++i) {
    const double beta = -std::numbers::pi / 2 + std::numbers::pi * i / n;
    if (dist(beta) < best) best = dist(beta), best_beta = beta;
  }
  double lo = best_beta - std::numbers::pi / n, hi = best_beta + std::numbers::pi / n;
  const double gr = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 100; ++it) {
    const double m1 = hi - gr * (hi - lo), m2 = lo + gr * (hi - lo);
    if (dist(m1) < dist(m2))
      hi = m2;
    else
      lo = m1;
  }
  return dist(0.5 * (lo + hi));
}

TEST(Wgs84, CentreRegionRoundTripAndNearestPoint) {
  // Points within 60 km of the centre, including the evolute (|rho| < a e^2 = 42.7 km) and the
  // equatorial plane and the axis, and the centre itself.
  std::vector<Eigen::Vector3d> points = {{0, 0, 0},       {1e-3, 0, 0},        {20.0, 0, 0},
                                         {0, 42.0, 0},    {0, 0, 10.0},        {0, 0, -1.0},
                                         {5.0, 3.0, 0.2}, {-30.0, 10.0, -0.05}};
  for (int i = 0; i < 200; ++i) {
    const double t = i * 0.7;
    points.emplace_back(60.0 * std::sin(1.3 * t) * std::cos(t), 60.0 * std::sin(t) * 0.5,
                        0.3 * std::cos(2.1 * t) * (i % 3 == 0 ? 100.0 : 1.0));
  }
  for (const auto& r : points) {
    const Geodetic g = EcefToGeodetic(r);
    ASSERT_TRUE(std::isfinite(g.lat_rad) && std::isfinite(g.height_km)) << r.transpose();
    const Eigen::Vector3d r2 = GeodeticToEcef(g);
    ASSERT_LT((r2 - r).norm(), 1e-9) << r.transpose();
    const double d = BruteForceDistanceToEllipsoid(std::hypot(r.x(), r.y()), r.z());
    ASSERT_NEAR(-g.height_km, d, 1e-6) << r.transpose();
  }
}

TEST(Wgs84, GeocentricRoundTripAndGeodeticAgreement) {
  for (double lat_deg = -90.0; lat_deg <= 90.0; lat_deg += 7.5) {
    for (double h : {0.0, 500.0, 30000.0}) {
      const Geodetic g{lat_deg * kDeg, 1.1, h};
      const GeocentricSpherical s = GeodeticToGeocentric(g);
      const Eigen::Vector3d r = GeodeticToEcef(g);
      EXPECT_LT((GeocentricToEcef(s) - r).norm(), 1e-9);
      const GeocentricSpherical s2 = EcefToGeocentric(r);
      EXPECT_NEAR(s2.radius_km, s.radius_km, 1e-9);
      EXPECT_NEAR(s2.lat_rad, s.lat_rad, 1e-13);
      // Geocentric latitude is closer to the equator than geodetic, equal at poles and equator.
      EXPECT_LE(std::abs(s.lat_rad), std::abs(g.lat_rad) + 1e-15);
    }
  }
  // tan(lat_gc) = (1 - e^2) tan(lat_gd) on the ellipsoid surface.
  const Geodetic g{0.7, 0.0, 0.0};
  EXPECT_NEAR(std::tan(GeodeticToGeocentric(g).lat_rad), (1 - kWgs84E2) * std::tan(0.7), 1e-14);
}

TEST(Wgs84, NedRotationMatchesTheEcefFrames) {
  for (double lat_deg : {-90.0, -60.0, -10.0, 0.0, 33.0, 80.0, 90.0}) {
    const Geodetic g{lat_deg * kDeg, -0.4, 300.0};
    const GeocentricSpherical s = GeodeticToGeocentric(g);
    const double psi = g.lat_rad - s.lat_rad;
    EXPECT_NEAR(psi, GeodeticMinusGeocentricLatitude_rad(g), 1e-16);
    const Eigen::Matrix3d gd = EcefFromNed(g.lat_rad, g.lon_rad);
    const Eigen::Matrix3d gc = EcefFromNed(s.lat_rad, s.lon_rad);
    EXPECT_LT((gd.transpose() * gd - Eigen::Matrix3d::Identity()).norm(), 1e-15);
    EXPECT_NEAR(gd.determinant(), 1.0, 1e-15);
    const Eigen::Vector3d v_gc(1234.5, -678.9, 40000.0);
    const Eigen::Vector3d expected = gd.transpose() * gc * v_gc;
    const Eigen::Vector3d v_gd = GeocentricNedToGeodeticNed(v_gc, psi);
    EXPECT_LT((v_gd - expected).norm(), 1e-9);
    EXPECT_LT((GeodeticNedToGeocentricNed(v_gd, psi) - v_gc).norm(), 1e-9);
    // Down of the geodetic frame is the ellipsoid's inward normal: it points at -r at the poles.
    if (std::abs(lat_deg) == 90.0) {
      EXPECT_LT((gd.col(2) + GeodeticToEcef(g).normalized()).norm(), 1e-12);
    }
  }
}

}  // namespace
}  // namespace magcal::geo
