// Track sampling and the convenience ECEF positions: consistency with the primitives and errors
// that name the failing time.
#include <gtest/gtest.h>

#include "magcal/core/error.h"
#include "magcal/orbit/track.h"

namespace magcal::orbit {
namespace {

const char* kVanguard1 = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
const char* kVanguard2 = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";
// MINOTAUR R/B of the verification set: sub-orbital, decays within 60 minutes of its epoch.
const char* kMinotaur1 = "1 28872U 05037B   05333.02012661  .25992681  00000-0  24476-3 0  1534";
const char* kMinotaur2 = "2 28872  96.4736 157.9986 0303955 244.0492 110.6523 16.46015938 10708";

TEST(Track, PositionsEcefMatchPrimitives) {
  const Sgp4 sgp4(Tle::Parse(kVanguard1, kVanguard2));
  Eigen::VectorXd t(4);
  const double e = sgp4.tle().epoch_unix_s;
  t << e, e + 60.0, e + 3600.0, e - 86400.0;
  const Eigen::Matrix3Xd r = PositionsEcefKm(sgp4, t);
  ASSERT_EQ(r.cols(), 4);
  for (int i = 0; i < 4; ++i) {
    const JulianDate jd = JulianDateFromUnix(t[i]);
    const Eigen::Vector3d expect = EcefFromTeme(jd) * sgp4.PropagateJulian(jd).r_teme_km;
    EXPECT_LT((r.col(i) - expect).norm(), 1e-6);
    // Unix-time propagation agrees with Julian-date propagation to the resolution of a Unix
    // double (~0.2 us, ~2 mm at these speeds).
    EXPECT_LT((sgp4.PropagateUnix(t[i]).r_teme_km - sgp4.PropagateJulian(jd).r_teme_km).norm(),
              1e-5);
  }
}

TEST(Track, SampleTrackCountsAndTimes) {
  const Sgp4 sgp4(Tle::Parse(kVanguard1, kVanguard2));
  const double start = sgp4.tle().epoch_unix_s;
  const std::vector<TrackPoint> track = SampleTrack(sgp4, start, start + 600.0, 60.0);
  ASSERT_EQ(track.size(), 11u);  // both ends included
  EXPECT_DOUBLE_EQ(track.back().unix_s, start + 600.0);
  EXPECT_NEAR(track[5].minutes_since_epoch, 5.0, 1e-9);
  for (const TrackPoint& p : track) {
    EXPECT_LT((geo::GeodeticToEcef(p.geodetic) - p.r_ecef_km).norm(), 1e-9);
    EXPECT_NEAR(p.r_teme_km.norm(), p.r_ecef_km.norm(), 1e-9);  // a rotation
  }
  EXPECT_EQ(SampleTrack(sgp4, start, start + 599.0, 60.0).size(), 10u);
  EXPECT_THROW(SampleTrack(sgp4, start, start + 600.0, 0.0), InputError);
  EXPECT_THROW(SampleTrack(sgp4, start, start - 1.0, 1.0), InputError);
  EXPECT_THROW(SampleTrack(sgp4, start, start + 1e9, 1e-3, 1000), InputError);
}

TEST(Track, DecayNamesTheTime) {
  TleParseOptions o;
  const Sgp4 sgp4(Tle::Parse(kMinotaur1, kMinotaur2, "MINOTAUR R/B", o));
  ASSERT_EQ(sgp4.init_status(), Sgp4Status::kOk);
  const double e = sgp4.tle().epoch_unix_s;
  Eigen::VectorXd t(3);
  t << e, e + 1800.0, e + 3600.0;  // decayed by 60 minutes (verification set: lost in 50)
  try {
    PositionsEcefKm(sgp4, t);
    FAIL() << "expected InputError";
  } catch (const InputError& err) {
    const std::string what = err.what();
    EXPECT_NE(what.find(FormatIso8601Utc(e + 3600.0, 3)), std::string::npos) << what;
    EXPECT_NE(what.find("decayed"), std::string::npos) << what;
    EXPECT_NE(what.find("MINOTAUR"), std::string::npos) << what;
  }
  EXPECT_EQ(sgp4.PropagateUnix(e + 3600.0).status, Sgp4Status::kDecayed);
}

}  // namespace
}  // namespace magcal::orbit
