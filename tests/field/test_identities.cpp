// Identities the field must satisfy whatever the coefficients: B = -grad V, the elements'
// definitions, agreement of the geodetic, geocentric and ECEF paths, continuity at the poles and
// at the epochs, secular variation = time derivative; plus the models' date and position checks.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/model_file.h"
#include "magcal/field/reference.h"
#include "magcal/geo/wgs84.h"

namespace magcal::field {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<geo::Geodetic> SamplePoints() {
  std::vector<geo::Geodetic> pts;
  for (double lat : {-90.0, -89.999999, -75.0, -33.3, 0.0, 12.5, 45.0, 80.0, 89.9999, 90.0}) {
    for (double lon : {-180.0, -97.0, 0.0, 45.0, 170.0}) {
      for (double h : {-5.0, 0.0, 400.0, 2000.0, 36000.0})
        pts.push_back({lat * kDeg, lon * kDeg, h});
    }
  }
  return pts;
}

TEST(FieldIdentities, FieldIsMinusGradientOfPotential) {
  for (const char* name : {"igrf14", "wmm2025"}) {
    const MagneticModel model = MagneticModel::Builtin(name);
    const double year = std::string(name) == "igrf14" ? 2012.7 : 2026.2;
    for (const geo::Geodetic& g : SamplePoints()) {
      const Eigen::Vector3d r = geo::GeodeticToEcef(g);
      const double step_km = 1e-3;
      Eigen::Vector3d grad;
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d rp = r, rm = r;
        rp[k] += step_km;
        rm[k] -= step_km;
        grad[k] = (model.Potential(year, geo::EcefToGeocentric(rp)) -
                   model.Potential(year, geo::EcefToGeocentric(rm))) /
                  (2 * step_km);
      }
      const Eigen::Vector3d b = model.FieldEcef(year, r);
      ASSERT_LT((b + grad).norm(), 2e-3) << name << " lat " << g.lat_rad / kDeg << " lon "
                                         << g.lon_rad / kDeg << " h " << g.height_km;
    }
  }
}

TEST(FieldIdentities, ElementsFollowTheirDefinitions) {
  const MagneticModel model = MagneticModel::Builtin("igrf");
  for (const geo::Geodetic& g : SamplePoints()) {
    const FieldElements e = model.Evaluate(2021.3, g);
    const double f2 = e.x_nT * e.x_nT + e.y_nT * e.y_nT + e.z_nT * e.z_nT;
    EXPECT_NEAR(e.f_nT * e.f_nT, f2, 1e-9 * f2);
    EXPECT_NEAR(e.h_nT, std::hypot(e.x_nT, e.y_nT), 1e-9 * e.f_nT);
    EXPECT_NEAR(e.h_nT * std::cos(e.declination_rad), e.x_nT, 1e-9 * e.f_nT);
    EXPECT_NEAR(e.h_nT * std::sin(e.declination_rad), e.y_nT, 1e-9 * e.f_nT);
    EXPECT_NEAR(e.f_nT * std::sin(e.inclination_rad), e.z_nT, 1e-9 * e.f_nT);
    EXPECT_GT(e.f_nT, 1.0);
  }
}

TEST(FieldIdentities, GeodeticGeocentricAndEcefPathsAgree) {
  const MagneticModel model = MagneticModel::Builtin("wmm");
  for (const geo::Geodetic& g : SamplePoints()) {
    const FieldElements gd = model.Evaluate(2027.0, g);
    const geo::GeocentricSpherical s = geo::GeodeticToGeocentric(g);
    const FieldElements gc = model.EvaluateGeocentric(2027.0, s);
    const double psi = g.lat_rad - s.lat_rad;
    const Eigen::Vector3d rotated = geo::GeocentricNedToGeodeticNed(gc.b_ned_nT(), psi);
    EXPECT_LT((rotated - gd.b_ned_nT()).norm(), 1e-8 * gd.f_nT);
    EXPECT_NEAR(gc.f_nT, gd.f_nT, 1e-9 * gd.f_nT);
    const Eigen::Vector3d rate = geo::GeocentricNedToGeodeticNed(gc.bdot_ned_nT_per_yr(), psi);
    EXPECT_LT((rate - gd.bdot_ned_nT_per_yr()).norm(), 1e-8 * gd.f_nT);
    // ECEF: B_ecef = R_ecef_from_ned(geodetic) * B_ned(geodetic).
    const Eigen::Vector3d b_ecef = model.FieldEcef(2027.0, geo::GeodeticToEcef(g));
    EXPECT_LT((geo::EcefFromNed(g.lat_rad, g.lon_rad) * gd.b_ned_nT() - b_ecef).norm(),
              1e-8 * gd.f_nT);
  }
}

TEST(FieldIdentities, FiniteAndContinuousAtThePoles) {
  const MagneticModel model = MagneticModel::Builtin("igrf14");
  for (double pole : {90.0, -90.0}) {
    for (double h : {0.0, 700.0}) {
      const Eigen::Vector3d at_pole =
          model.FieldEcef(2024.0, geo::GeodeticToEcef({pole * kDeg, 0.0, h}));
      ASSERT_TRUE(at_pole.allFinite());
      // The pole seen from any meridian is the same point: the same vector in ECEF.
      for (double lon : {-120.0, 33.0, 179.0}) {
        const FieldElements e = model.Evaluate(2024.0, {pole * kDeg, lon * kDeg, h});
        ASSERT_TRUE(std::isfinite(e.x_nT) && std::isfinite(e.y_nT) && std::isfinite(e.z_nT));
        const Eigen::Vector3d b = geo::EcefFromNed(pole * kDeg, lon * kDeg) * e.b_ned_nT();
        EXPECT_LT((b - at_pole).norm(), 1e-6) << pole << " " << lon;
      }
      // Approaching the pole along meridians: the ECEF field converges to the pole's value,
      // linearly in the distance (the field is smooth there: its horizontal gradient is a few
      // nT/km, i.e. ~1e3 nT per degree; 5e3 nT/deg bounds it).
      for (double lon : {0.0, 100.0, -50.0}) {
        std::vector<double> diffs;
        for (double eps_deg : {1e-2, 1e-4, 1e-6, 1e-8}) {
          const geo::Geodetic g{(pole - std::copysign(eps_deg, pole)) * kDeg, lon * kDeg, h};
          const FieldElements e = model.Evaluate(2024.0, g);
          const Eigen::Vector3d b = geo::EcefFromNed(g.lat_rad, g.lon_rad) * e.b_ned_nT();
          diffs.push_back((b - at_pole).norm());
          EXPECT_LT(diffs.back(), 5e3 * eps_deg + 1e-6) << pole << " " << lon << " " << eps_deg;
        }
        // Linear convergence: each step of 100x closer shrinks the difference 100x.
        EXPECT_NEAR(diffs[1] / diffs[0], 1e-2, 1e-3) << pole << " " << lon;
        EXPECT_NEAR(diffs[2] / diffs[1], 1e-2, 1e-3) << pole << " " << lon;
      }
    }
  }
}

TEST(FieldIdentities, SecularVariationIsTheTimeDerivative) {
  for (auto [name, year] : {std::pair{"igrf14", 1963.1}, std::pair{"igrf14", 2017.4},
                            std::pair{"igrf14", 2027.0}, std::pair{"wmm2025", 2025.9}}) {
    const MagneticModel model = MagneticModel::Builtin(name);
    for (const geo::Geodetic& g :
         {geo::Geodetic{0.3, 1.0, 100.0}, geo::Geodetic{-1.2, -2.0, 0.0}}) {
      const FieldElements e = model.Evaluate(year, g);
      const double dt = 0.01;
      const FieldElements ep = model.Evaluate(year + dt, g), em = model.Evaluate(year - dt, g);
      EXPECT_NEAR(e.xdot_nT_per_yr, (ep.x_nT - em.x_nT) / (2 * dt), 1e-6) << name << year;
      EXPECT_NEAR(e.ydot_nT_per_yr, (ep.y_nT - em.y_nT) / (2 * dt), 1e-6) << name << year;
      EXPECT_NEAR(e.zdot_nT_per_yr, (ep.z_nT - em.z_nT) / (2 * dt), 1e-6) << name << year;
      // The derived rates: H, F, D, I are nonlinear in B; central differences are second order.
      EXPECT_NEAR(e.fdot_nT_per_yr, (ep.f_nT - em.f_nT) / (2 * dt), 1e-4);
      EXPECT_NEAR(e.hdot_nT_per_yr, (ep.h_nT - em.h_nT) / (2 * dt), 1e-4);
      EXPECT_NEAR(e.declination_dot_rad_per_yr,
                  (ep.declination_rad - em.declination_rad) / (2 * dt), 1e-8);
      EXPECT_NEAR(e.inclination_dot_rad_per_yr,
                  (ep.inclination_rad - em.inclination_rad) / (2 * dt), 1e-8);
    }
  }
}

TEST(IgrfTimeDependence, EpochCoefficientsDegreesAndContinuity) {
  const MagneticModel igrf = MagneticModel::Builtin("igrf14");
  EXPECT_EQ(igrf.name(), "IGRF-14");
  EXPECT_EQ(igrf.max_degree(), 13);
  EXPECT_DOUBLE_EQ(igrf.valid_from_year(), 1900.0);
  EXPECT_DOUBLE_EQ(igrf.valid_to_year(), 2030.0);
  EXPECT_DOUBLE_EQ(igrf.reference_radius_km(), 6371.2);
  std::vector<double> g(NumPacked(kMaxDegree)), h(g.size()), gd(g.size()), hd(g.size());
  // Published IGRF-14 coefficients (IAGA V-MOD, 2024): g_1^0 = -29496.57 nT in 2010 (DGRF),
  // -29350.0 nT in 2025 with secular variation 12.6 nT/yr; g_11^0 = 2.7 nT in 2000.
  EXPECT_EQ(igrf.CoefficientsAt(2010.0, g.data(), h.data(), gd.data(), hd.data()), 13);
  EXPECT_DOUBLE_EQ(g[PackedIndex(1, 0)], -29496.57);
  EXPECT_EQ(igrf.CoefficientsAt(2025.0, g.data(), h.data(), gd.data(), hd.data()), 13);
  EXPECT_DOUBLE_EQ(g[PackedIndex(1, 0)], -29350.0);
  EXPECT_DOUBLE_EQ(gd[PackedIndex(1, 0)], 12.6);
  // Before 2000 the model is degree 10; from 2000 degree 13.
  EXPECT_EQ(igrf.CoefficientsAt(1990.0, g.data(), h.data(), nullptr, nullptr), 10);
  EXPECT_EQ(igrf.CoefficientsAt(1997.5, g.data(), h.data(), nullptr, nullptr), 13);
  EXPECT_DOUBLE_EQ(g[PackedIndex(11, 0)], 0.5 * 2.7);  // halfway from 0 (1995) to 2.7 (2000)
  // The field is continuous across each epoch boundary.
  const geo::Geodetic p{0.5, -1.0, 300.0};
  for (double epoch = 1905.0; epoch <= 2025.0; epoch += 5.0) {
    const double f_before = igrf.Evaluate(epoch - 1e-9, p).f_nT;
    const double f_after = igrf.Evaluate(epoch + 1e-9, p).f_nT;
    EXPECT_NEAR(f_before, f_after, 1e-4) << epoch;
  }
  const MagneticModel wmm = MagneticModel::Builtin("WMM");
  EXPECT_EQ(wmm.name(), "WMM-2025");
  EXPECT_EQ(wmm.max_degree(), 12);
  EXPECT_DOUBLE_EQ(wmm.valid_from_year(), 2025.0);
  EXPECT_DOUBLE_EQ(wmm.valid_to_year(), 2030.0);
}

TEST(ModelChecks, DatesAndImpossiblePositions) {
  const MagneticModel wmm = MagneticModel::Builtin("wmm2025");
  EXPECT_TRUE(wmm.IsValidAt(2025.0));
  EXPECT_TRUE(wmm.IsValidAt(2030.0));
  EXPECT_FALSE(wmm.IsValidAt(2024.99));
  EXPECT_THROW(wmm.CheckDate(2031.0, DatePolicy::kError, "--date"), InputError);
  EXPECT_NO_THROW(wmm.CheckDate(2031.0, DatePolicy::kAllow));
  EXPECT_THROW(wmm.CheckDate(std::nan(""), DatePolicy::kAllow), InputError);
  // A 2024 log refused by WMM2025 names the model that covers it; 2031 has none to name.
  const auto why = [&](double year) {
    try {
      wmm.CheckDate(year, DatePolicy::kError, "log");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(why(2024.2).find("use --ref-model igrf"), std::string::npos) << why(2024.2);
  EXPECT_EQ(why(2031.0).find("use --ref-model igrf"), std::string::npos) << why(2031.0);
  // Outside the validity the model still evaluates (linear extrapolation), like GeographicLib.
  EXPECT_TRUE(std::isfinite(wmm.Evaluate(2032.0, {0.1, 0.2, 0.0}).f_nT));
  EXPECT_THROW(wmm.Evaluate(2026.0, {91.0 * kDeg, 0.0, 0.0}), InputError);
  EXPECT_THROW(wmm.Evaluate(2026.0, {-90.001 * kDeg, 0.0, 0.0}), InputError);
  EXPECT_THROW(wmm.Evaluate(2026.0, {0.0, 0.0, -6400.0}), InputError);
  EXPECT_THROW(wmm.Evaluate(2026.0, {0.0, std::nan(""), 0.0}), InputError);
  EXPECT_THROW(wmm.EvaluateGeocentric(2026.0, {0.0, 0.0, 0.0}), InputError);
  EXPECT_THROW(wmm.EvaluateGeocentric(2026.0, {-1.0, 0.0, 0.0}), InputError);
  EXPECT_THROW(wmm.FieldEcef(2026.0, Eigen::Vector3d::Zero()), InputError);
  EXPECT_NO_THROW(wmm.Evaluate(2026.0, {90.0 * kDeg, 0.0, -6000.0}));  // deep, still this side
  EXPECT_THROW(MagneticModel::Builtin("igrf13"), InputError);
}

TEST(Reference, MagnitudeAlongATrack) {
  const MagneticModel igrf = MagneticModel::Builtin("igrf");
  const int n = 50;
  Eigen::VectorXd t(n), lat(n), lon(n), h(n);
  Eigen::Matrix3Xd r(3, n);
  for (int i = 0; i < n; ++i) {
    t[i] = ParseIso8601Utc("2010-12-01T00:00:00Z") + 60.0 * i;
    lat[i] = (-89.0 + 3.6 * i) * kDeg;
    lon[i] = (-170.0 + 7.0 * i) * kDeg;
    h[i] = 650.0 + i;
    r.col(i) = geo::GeodeticToEcef({lat[i], lon[i], h[i]});
  }
  ReferenceSummary summary;
  const Eigen::VectorXd f = FieldMagnitudeAlong(igrf, t, r, {}, &summary);
  const Eigen::VectorXd fg = FieldMagnitudeAlongGeodetic(igrf, t, lat, lon, h);
  ASSERT_EQ(f.size(), n);
  EXPECT_EQ(summary.num_samples, n);
  EXPECT_EQ(summary.num_outside_validity, 0);
  for (int i = 0; i < n; ++i) {
    const double year = DecimalYearFromUnix(t[i]);
    EXPECT_NEAR(f[i], igrf.Evaluate(year, {lat[i], lon[i], h[i]}).f_nT, 1e-7 * f[i]);
    EXPECT_NEAR(fg[i], f[i], 1e-7 * f[i]);
    EXPECT_GT(f[i], 15000.0);  // a LEO field is 18-55 uT
    EXPECT_LT(f[i], 60000.0);
  }
  // A sample outside the validity: refused by default, counted when allowed.
  Eigen::VectorXd t_bad = t;
  t_bad[7] = ParseIso8601Utc("2031-06-01");
  EXPECT_THROW(FieldMagnitudeAlong(igrf, t_bad, r), InputError);
  ReferenceOptions allow;
  allow.dates = DatePolicy::kAllow;
  EXPECT_NO_THROW(FieldMagnitudeAlong(igrf, t_bad, r, allow, &summary));
  EXPECT_EQ(summary.num_outside_validity, 1);
  EXPECT_EQ(summary.first_outside_validity, 7);
  // Size mismatch and impossible positions.
  EXPECT_THROW(FieldMagnitudeAlong(igrf, t.head(3), r), InputError);
  Eigen::Matrix3Xd r_bad = r;
  r_bad.col(3).setZero();
  try {
    FieldMagnitudeAlong(igrf, t, r_bad);
    ADD_FAILURE() << "no error for a position at the centre";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sample 3"), std::string::npos) << e.what();
  }
}

TEST(Batch, VectorisedCallsEqualThePointwiseOnes) {
  const MagneticModel igrf = MagneticModel::Builtin("igrf14");
  const std::vector<geo::Geodetic> pts = SamplePoints();
  const Eigen::Index n = static_cast<Eigen::Index>(pts.size());
  Eigen::VectorXd year(n), lat(n), lon(n), h(n);
  Eigen::Matrix3Xd r(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    year[i] = 1990.0 + 0.3 * (i % 100);  // dates change and repeat
    lat[i] = pts[i].lat_rad;
    lon[i] = pts[i].lon_rad;
    h[i] = pts[i].height_km;
    r.col(i) = geo::GeodeticToEcef(pts[i]);
  }
  const Eigen::Matrix3Xd ned = igrf.FieldNedMany(year, lat, lon, h);
  const Eigen::Matrix3Xd ecef = igrf.FieldEcefMany(year, r);
  // Into a block of a larger matrix: the other columns are untouched.
  Eigen::Matrix3Xd big = Eigen::Matrix3Xd::Constant(3, n + 4, -1.0);
  igrf.FieldEcefInto(year, r, big.middleCols(2, n));
  EXPECT_TRUE((big.leftCols(2).array() == -1.0).all());
  EXPECT_TRUE((big.rightCols(2).array() == -1.0).all());
  for (Eigen::Index i = 0; i < n; ++i) {
    const FieldElements e = igrf.Evaluate(year[i], pts[i]);
    EXPECT_LT((ned.col(i) - e.b_ned_nT()).norm(), 1e-9 * e.f_nT) << i;
    EXPECT_LT((ecef.col(i) - igrf.FieldEcef(year[i], r.col(i))).norm(), 1e-9 * e.f_nT) << i;
    EXPECT_EQ(big.col(i + 2), ecef.col(i));
  }
  Eigen::Matrix3Xd wrong(3, n - 1);
  EXPECT_THROW(igrf.FieldEcefInto(year, r, wrong), InputError);
}

TEST(Md5, Rfc1321TestSuite) {
  // RFC 1321, appendix A.5.
  EXPECT_EQ(Md5Hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  EXPECT_EQ(Md5Hex("a"), "0cc175b9c0f1b6a831c399e269772661");
  EXPECT_EQ(Md5Hex("abc"), "900150983cd24fb0d6963f7d28e17f72");
  EXPECT_EQ(Md5Hex("message digest"), "f96b697d7cb7938d525a2f31aaf161d0");
  EXPECT_EQ(Md5Hex("abcdefghijklmnopqrstuvwxyz"), "c3fcd3d76192e4007dfb496cca67e13b");
  EXPECT_EQ(
      Md5Hex("12345678901234567890123456789012345678901234567890123456789012345678901234567890"),
      "57edf4a22be3c955ac49da2e2107b67a");
  EXPECT_EQ(RecognisedOfficialFile("d41d8cd98f00b204e9800998ecf8427e"), "");
  EXPECT_NE(RecognisedOfficialFile("3606931c15c9234d9ba8e2e91b729cb0"), "");
}

}  // namespace
}  // namespace magcal::field
