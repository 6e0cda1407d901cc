// SGP4/SDP4 against the verification set of Vallado, Crawford, Hujsak & Kelso (AIAA 2006-6753):
// every element set of SGP4-VER.TLE propagated over its time span must match tcppver.out (the
// reference C++ output) within 2e-7 km and 2e-7 km/s on every line, and the sets that must fail
// must fail with the published error codes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "common/ci.h"
#include "magcal/core/error.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"

namespace magcal::orbit {
namespace {

const std::string kDir = MAGCAL_SGP4_VERIFICATION_DIR;

struct Case {
  Tle tle;
  double start_min = 0, stop_min = 0, step_min = 0;
};

struct RefLine {
  double t_min;
  double r[3], v[3];
};

bool VerificationFilesPresent() {
  return std::filesystem::exists(kDir + "/SGP4-VER.TLE") &&
         std::filesystem::exists(kDir + "/tcppver.out");
}

std::vector<Case> ReadCases() {
  std::ifstream in(kDir + "/SGP4-VER.TLE");
  std::vector<std::string> lines;
  for (std::string s; std::getline(in, s);) {
    if (!s.empty() && s.back() == '\r') s.pop_back();
    lines.push_back(s);
  }
  std::vector<Case> cases;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    if (lines[i].rfind("1 ", 0) != 0) continue;
    Case c;
    TleParseOptions o;
    o.verify_checksum = false;     // the set carries bad checksums on purpose (33333..33335)
    o.allow_trailing_text = true;  // line 2 carries start, stop and step after column 69
    o.file = "SGP4-VER.TLE";
    o.line1_number = i + 1;
    c.tle = Tle::Parse(lines[i], lines[i + 1], "", o);
    std::istringstream tail(lines[i + 1].substr(69));
    tail >> c.start_min >> c.stop_min >> c.step_min;
    EXPECT_FALSE(tail.fail()) << "line " << i + 2;
    cases.push_back(c);
    ++i;
  }
  return cases;
}

// Blocks of tcppver.out in file order: "NNNNN xx" then lines "t x y z vx vy vz [...]".
std::vector<std::pair<int, std::vector<RefLine>>> ReadReference() {
  std::ifstream in(kDir + "/tcppver.out");
  std::vector<std::pair<int, std::vector<RefLine>>> blocks;
  for (std::string s; std::getline(in, s);) {
    if (s.find("xx") != std::string::npos) {
      blocks.emplace_back(std::stoi(s), std::vector<RefLine>{});
      continue;
    }
    std::istringstream ls(s);
    RefLine r;
    ls >> r.t_min >> r.r[0] >> r.r[1] >> r.r[2] >> r.v[0] >> r.v[1] >> r.v[2];
    if (!ls.fail()) blocks.back().second.push_back(r);
  }
  return blocks;
}

// The times of the reference program: 0, then start, start + step, ... <= stop (0 not twice),
// then stop itself if the steps missed it.
std::vector<double> Times(const Case& c) {
  std::vector<double> t{0.0};
  double ts = c.start_min;
  while (ts <= c.stop_min) {
    if (!(ts == c.start_min && ts == 0.0)) t.push_back(ts);
    ts += c.step_min;
  }
  if (ts - c.stop_min < c.step_min - 1e-6) t.push_back(c.stop_min);
  return t;
}

using Invoke = std::function<Sgp4Result(const Sgp4&, double minutes)>;

// Propagates every case over its span with `invoke` and compares with tcppver.out.
void CheckAgainstReference(const Invoke& invoke) {
  const std::vector<Case> cases = ReadCases();
  const auto blocks = ReadReference();
  ASSERT_EQ(cases.size(), 33u);
  ASSERT_EQ(blocks.size(), cases.size());

  constexpr double kTol = 2e-7;               // km and km/s: the bar of the published comparison
  std::vector<std::pair<int, int>> failures;  // (satellite, status) in file order
  int lines_checked = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const auto& [satnum, ref] = blocks[k];
    ASSERT_EQ(c.tle.satellite_number, satnum);
    const Sgp4 sgp4(c.tle);  // WGS-72, improved mode: the verification set's conventions
    if (sgp4.init_status() != Sgp4Status::kOk) {
      // The reference program printed a stale line for a set that fails at the epoch.
      failures.emplace_back(satnum, static_cast<int>(sgp4.init_status()));
      EXPECT_EQ(ref.size(), 1u) << satnum;
      continue;
    }
    const std::vector<double> times = Times(c);
    ASSERT_LE(ref.size(), times.size()) << satnum;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      ASSERT_NEAR(ref[i].t_min, times[i], 1e-6) << satnum;
      const Sgp4Result s = invoke(sgp4, times[i]);
      ASSERT_EQ(s.status, Sgp4Status::kOk) << satnum << " t=" << times[i];
      for (int j = 0; j < 3; ++j) {
        EXPECT_NEAR(s.r_teme_km[j], ref[i].r[j], kTol)
            << "satellite " << satnum << " t=" << times[i] << " min, r[" << j << "]";
        EXPECT_NEAR(s.v_teme_km_s[j], ref[i].v[j], kTol)
            << "satellite " << satnum << " t=" << times[i] << " min, v[" << j << "]";
      }
      ++lines_checked;
    }
    if (ref.size() < times.size()) {
      const Sgp4Result s = invoke(sgp4, times[ref.size()]);
      EXPECT_NE(s.status, Sgp4Status::kOk)
          << satnum << ": the reference stops before t=" << times[ref.size()];
      failures.emplace_back(satnum, static_cast<int>(s.status));
    }
  }
  EXPECT_EQ(lines_checked, 700 - 33 - 1);  // every data line but the stale one

  // The sets that must fail, in file order, are those whose output stops early; their error
  // codes are those python-sgp4's tests expect of the reference code on this file
  // ([1, 1, 6, 6, 4, 3, 6]: 1 mean eccentricity, 6 decayed, 4 semi-latus rectum < 0, 3 perturbed
  // eccentricity), and the numbers are the ones SGP4-VER.TLE's comments announce (e.g. 33333,
  // "check error code 4").
  const std::vector<std::pair<int, int>> expected = {{22312, 1}, {28350, 1}, {28872, 6}, {29141, 6},
                                                     {33333, 4}, {33334, 3}, {20413, 6}};
  EXPECT_EQ(failures, expected);
}

// Without the verification files the test is skipped on a developer's machine, and fails in CI
// (CI=true), where tools/install-deps.sh installs them: a missing file must not pass silently.
#define MAGCAL_REQUIRE_VERIFICATION_SET()                                             \
  if (!VerificationFilesPresent()) {                                                  \
    if (magcal::testing::InCi()) {                                                    \
      FAIL() << "SGP4 verification set not found in " << kDir << " (CI=true)";        \
    }                                                                                 \
    GTEST_SKIP() << "SGP4 verification set not found in " << kDir                     \
                 << " (install Debian's python3-sgp4, or configure with "             \
                    "-DMAGCAL_SGP4_VERIFICATION_DIR)";                                \
  }

TEST(Sgp4Verification, EveryCaseMatchesTcppverInMinutesSinceEpoch) {
  MAGCAL_REQUIRE_VERIFICATION_SET();
  CheckAgainstReference([](const Sgp4& s, double t) { return s.Propagate(t); });
}

TEST(Sgp4Verification, EveryCaseMatchesTcppverFromJulianDates) {
  // The same from absolute times, as a user's timestamps arrive: epoch + t as a split Julian
  // date (whole days into `day`; t - 1440 whole is exact).
  MAGCAL_REQUIRE_VERIFICATION_SET();
  CheckAgainstReference([](const Sgp4& s, double t) {
    const double whole = std::floor(t / 1440.0);
    const JulianDate jd{s.tle().epoch_jd.day + whole,
                        s.tle().epoch_jd.fraction + (t - 1440.0 * whole) / 1440.0};
    return s.PropagateJulian(jd);
  });
}

TEST(Sgp4, StatusesAndDeepSpaceBranch) {
  // Near-earth (period < 225 min) vs deep space, from the verification set's own comments.
  const Sgp4 near(
      Tle::Parse("1 06251U 62025E   06176.82412014  .00008885  00000-0  12808-3 0  3985",
                 "2 06251  58.0579  54.0425 0030035 139.1568 221.1854 15.56387291  6774"));
  EXPECT_FALSE(near.deep_space());
  EXPECT_EQ(near.init_status(), Sgp4Status::kOk);
  const Sgp4 deep(
      Tle::Parse("1 08195U 75081A   06176.33215444  .00000099  00000-0  11873-3 0   813",
                 "2 08195  64.1586 279.0717 6877146 264.7651  20.2257  2.00491383225656"));
  EXPECT_TRUE(deep.deep_space());
  // A propagation that fails yields NaN, never a plausible-looking vector.
  TleParseOptions o;
  o.verify_checksum = false;
  const Sgp4 bad(Tle::Parse("1 33334U 78066F   06174.85818871  .00000620  00000-0  10000-3 0  6809",
                            "2 33334  68.4714 236.1303 5602877 123.7484 302.5767  0.00001000 67521",
                            "", o));
  EXPECT_EQ(bad.init_status(), Sgp4Status::kPerturbedEccentricityOutOfRange);
  const Sgp4Result r = bad.Propagate(10.0);
  EXPECT_EQ(r.status, Sgp4Status::kPerturbedEccentricityOutOfRange);
  EXPECT_TRUE(std::isnan(r.r_teme_km.x()));
  EXPECT_STRNE(Sgp4StatusMessage(Sgp4Status::kDecayed), Sgp4StatusMessage(Sgp4Status::kOk));
  // Any thread may share one propagator: Propagate is const and deterministic.
  EXPECT_EQ(deep.Propagate(5000.0).r_teme_km, deep.Propagate(5000.0).r_teme_km);
}

}  // namespace
}  // namespace magcal::orbit

namespace magcal::orbit {
namespace {

TEST(Sgp4, AfspcModeDiffersOnlyWhereTheTheorySaysSo) {
  // The two operation modes differ only in the epoch GMST (used by the deep-space resonance
  // terms) and in a node wrap of the low-inclination Lyddane branch (deep space): near-earth sets
  // must give identical results, resonant deep-space sets close ones (GMST formulas agree to
  // ~1e-8 rad).
  MAGCAL_REQUIRE_VERIFICATION_SET();
  Sgp4Options afspc;
  afspc.mode = Sgp4Mode::kAfspc;
  int near_checked = 0;
  for (const Case& c : ReadCases()) {
    const Sgp4 i(c.tle), a(c.tle, afspc);
    if (i.init_status() != Sgp4Status::kOk) continue;
    for (double t : Times(c)) {
      const Sgp4Result ri = i.Propagate(t), ra = a.Propagate(t);
      if (!ri.ok()) break;
      if (!i.deep_space()) {
        EXPECT_EQ(ri.r_teme_km, ra.r_teme_km) << c.tle.satellite_number;
        ++near_checked;
      } else if (c.tle.inclination_rad > 0.3 && t >= 0.0 && t <= 2880.0) {
        EXPECT_LT((ri.r_teme_km - ra.r_teme_km).norm(), 1e-3) << c.tle.satellite_number;
      }
    }
  }
  EXPECT_GT(near_checked, 100);
  std::string why;
  EXPECT_TRUE(afspc.IsValid(&why));
  Sgp4Options bad;
  bad.gravity = static_cast<GravityModel>(42);
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_FALSE(why.empty());
  EXPECT_THROW(Sgp4(ReadCases().front().tle, bad), InputError);
}

}  // namespace
}  // namespace magcal::orbit
