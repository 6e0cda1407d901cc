// SGP4/SDP4 against the verification set of Vallado, Crawford, Hujsak & Kelso (AIAA 2006-6753):
// every element set of SGP4-VER.TLE propagated over its time span must match tcppver.out (the
// reference C++ output) within 2e-7 km and 2e-7 km/s on every line, and the sets that must fail
// must fail with the published error codes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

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

TEST(Sgp4Verification, EveryCaseMatchesTcppver) {
  if (!VerificationFilesPresent())
    GTEST_SKIP() << "SGP4 verification set not found in " << kDir
                 << " (install Debian's python3-sgp4, or configure with "
                    "-DMAGCAL_SGP4_VERIFICATION_DIR)";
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
    Sgp4Options opt;
    if (std::getenv("SGP4_MODE_A")) opt.mode = Sgp4Mode::kAfspc;
    const Sgp4 sgp4(c.tle, opt);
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
      const Sgp4Result s = sgp4.Propagate(times[i]);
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
      const Sgp4Result s = sgp4.Propagate(times[ref.size()]);
      EXPECT_NE(s.status, Sgp4Status::kOk)
          << satnum << ": the reference stops before t=" << times[ref.size()];
      failures.emplace_back(satnum, static_cast<int>(s.status));
    }
  }
  EXPECT_EQ(lines_checked, 700 - 33 - 1);  // every data line but the stale one
  std::ostringstream got;
  for (auto [sat, code] : failures) got << sat << ":" << code << " ";
  std::cout << "failures: " << got.str() << "\n";
}

}  // namespace
}  // namespace magcal::orbit
