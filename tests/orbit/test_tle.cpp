// TLE parsing: fields against the published element set, the checksum rule, and every kind of
// malformed line giving an InputError at the right line and columns.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "common/ci.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/orbit/tle.h"

namespace magcal::orbit {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const std::string kL1 = "1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753";
const std::string kL2 = "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667";

// The checksum rule written out independently: digits count their value, '-' counts 1.
std::string WithChecksum(std::string line) {
  int sum = 0;
  for (int i = 0; i < 68; ++i) {
    if (line[i] >= '0' && line[i] <= '9') sum += line[i] - '0';
    if (line[i] == '-') ++sum;
  }
  line[68] = static_cast<char>('0' + sum % 10);
  return line;
}

std::string Replace(std::string line, int first_col, const std::string& text) {
  line.replace(static_cast<std::size_t>(first_col - 1), text.size(), text);
  return WithChecksum(line);
}

// Runs `f`, expects an InputError, returns it.
template <typename F>
InputError Catch(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "expected InputError";
  return InputError("none");
}

TEST(Tle, ParsesVanguard1) {
  const Tle t = Tle::Parse(kL1, kL2, "VANGUARD 1");
  EXPECT_EQ(t.name, "VANGUARD 1");
  EXPECT_EQ(t.satellite_number, 5);
  EXPECT_EQ(t.classification, 'U');
  EXPECT_EQ(t.international_designator, "58002B");
  EXPECT_EQ(t.epoch_year, 2000);
  EXPECT_DOUBLE_EQ(t.epoch_day_of_year, 179.78495062);
  // Day 179.78495062 of 2000 = 27 June 18:50:19.733568 (0.78495062 d = 67819.733568 s).
  EXPECT_NEAR(t.epoch_unix_s, ParseIso8601Utc("2000-06-27T18:50:19.733568Z"), 1e-5);
  EXPECT_DOUBLE_EQ(t.epoch_jd.day, 2451722.5);
  EXPECT_NEAR(t.epoch_jd.fraction, 0.78495062, 1e-14);
  EXPECT_DOUBLE_EQ(t.mean_motion_dot_rev_day2, 0.00000023);
  EXPECT_DOUBLE_EQ(t.mean_motion_ddot_rev_day3, 0.0);
  EXPECT_DOUBLE_EQ(t.bstar_per_earth_radii, 0.28098e-4);
  EXPECT_EQ(t.ephemeris_type, 0);
  EXPECT_EQ(t.element_set_number, 475);
  EXPECT_DOUBLE_EQ(t.inclination_rad, 34.2682 * kDeg);
  EXPECT_DOUBLE_EQ(t.raan_rad, 348.7242 * kDeg);
  EXPECT_DOUBLE_EQ(t.eccentricity, 0.1859667);
  EXPECT_DOUBLE_EQ(t.arg_perigee_rad, 331.7664 * kDeg);
  EXPECT_DOUBLE_EQ(t.mean_anomaly_rad, 19.3264 * kDeg);
  EXPECT_DOUBLE_EQ(t.mean_motion_rev_day, 10.82419157);
  EXPECT_EQ(t.revolution_number, 41366);
}

TEST(Tle, NegativeExponentFieldsAndYears) {
  // MOLNIYA 1-83 of the verification set: negative B*.
  const Tle t = Tle::Parse("1 21897U 92011A   06176.02341244 -.00001273  00000-0 -13525-3 0  3044",
                           "2 21897  62.1749 198.0096 7421690 253.0462  20.1561  2.01269994104880");
  EXPECT_DOUBLE_EQ(t.bstar_per_earth_radii, -0.13525e-3);
  EXPECT_DOUBLE_EQ(t.mean_motion_dot_rev_day2, -0.00001273);
  EXPECT_EQ(t.epoch_year, 2006);
  // Two-digit years: 57..99 -> 19xx, 00..56 -> 20xx.
  EXPECT_EQ(Tle::Parse(Replace(kL1, 19, "57"), kL2).epoch_year, 1957);
  EXPECT_EQ(Tle::Parse(Replace(kL1, 19, "56"), kL2).epoch_year, 2056);
  // A positive second derivative with a positive exponent sign.
  EXPECT_DOUBLE_EQ(Tle::Parse(Replace(kL1, 45, " 12345+1"), kL2).mean_motion_ddot_rev_day3, 1.2345);
}

TEST(Tle, Alpha5SatelliteNumbers) {
  // Alpha-5: A = 10, ..., H = 17, J = 18 (I skipped), ..., Z = 33 (O skipped).
  EXPECT_EQ(Tle::Parse(Replace(kL1, 3, "A0001"), Replace(kL2, 3, "A0001")).satellite_number,
            100001);
  EXPECT_EQ(Tle::Parse(Replace(kL1, 3, "J1234"), Replace(kL2, 3, "J1234")).satellite_number,
            181234);
  EXPECT_EQ(Tle::Parse(Replace(kL1, 3, "Z9999"), Replace(kL2, 3, "Z9999")).satellite_number,
            339999);
}

TEST(Tle, ChecksumOfTheVerificationSet) {
  // Every line of SGP4-VER.TLE carries a correct checksum except lines of the three sets made to
  // test errors: 33333 and 33335 on both lines, 33334 on line 1 (as python-sgp4's tests list).
  const std::string path = std::string(MAGCAL_SGP4_VERIFICATION_DIR) + "/SGP4-VER.TLE";
  if (!std::filesystem::exists(path)) {
    if (magcal::testing::InCi()) FAIL() << path << " not found (python3-sgp4; CI=true)";
    GTEST_SKIP() << path << " not found (python3-sgp4)";
  }
  std::ifstream in(path);
  int bad = 0, total = 0;
  std::set<std::string> bad_lines;
  for (std::string s; std::getline(in, s);) {
    if (s.size() < 69 || (s[0] != '1' && s[0] != '2') || s[1] != ' ') continue;
    ++total;
    if (TleChecksum(s) != s[68] - '0') {
      ++bad;
      bad_lines.insert(s.substr(0, 7));
    }
  }
  EXPECT_EQ(total, 66);
  EXPECT_EQ(bad_lines,
            (std::set<std::string>{"1 33333", "2 33333", "1 33334", "1 33335", "2 33335"}));
  EXPECT_EQ(bad, 5);
}

TEST(Tle, BadChecksum) {
  std::string l1 = kL1;
  l1[68] = '4';
  TleParseOptions o;
  o.file = "sat.tle";
  o.line1_number = 7;
  const InputError e = Catch([&] { Tle::Parse(l1, kL2, "", o); });
  EXPECT_EQ(e.file(), "sat.tle");
  EXPECT_EQ(e.line(), 7u);
  EXPECT_EQ(e.column(), "69");
  EXPECT_NE(e.message().find("checksum"), std::string::npos);
  std::string l2 = kL2;
  l2[68] = '0';
  const InputError e2 = Catch([&] { Tle::Parse(kL1, l2, "", o); });
  EXPECT_EQ(e2.line(), 8u);
  EXPECT_EQ(e2.column(), "69");
  // Accepted when checksums are not verified.
  o.verify_checksum = false;
  EXPECT_NO_THROW(Tle::Parse(l1, l2, "", o));
}

TEST(Tle, WrongLineLength) {
  const InputError e = Catch([&] { Tle::Parse(kL1.substr(0, 60), kL2); });
  EXPECT_NE(e.message().find("expected 69 characters, found 60"), std::string::npos) << e.message();
  EXPECT_NE(e.message().find("line 1"), std::string::npos);
  EXPECT_EQ(e.column(), "61-69");
  const InputError e2 = Catch([&] { Tle::Parse(kL1, kL2 + "99"); });
  EXPECT_NE(e2.message().find("found 71"), std::string::npos) << e2.message();
  // Trailing blanks and CR are not content.
  EXPECT_NO_THROW(Tle::Parse(kL1 + "  \r", kL2 + "\r\n"));
}

TEST(Tle, LettersInNumericFields) {
  struct Case {
    int line, col;
    std::string text, columns;
  };
  const Case cases[] = {
      {1, 21, "179.7849x062", "21-32"},  // epoch day
      {1, 19, "0O", "19-20"},            // epoch year with a letter O
      {1, 34, " .0000002a", "34-43"},    // mean motion derivative
      {1, 54, " 280g8-4", "54-61"},      // B*
      {1, 65, " 47x", "65-68"},          // element set number
      {2, 9, " 34.26B2", "9-16"},        // inclination
      {2, 18, "348.72e2", "18-25"},      // RAAN (no exponents in TLEs)
      {2, 27, "18596l7", "27-33"},       // eccentricity
      {2, 35, "331.7b64", "35-42"},      // argument of perigee
      {2, 44, " 19.32i4", "44-51"},      // mean anomaly
      {2, 53, "10.8241915x", "53-63"},   // mean motion
      {2, 64, "4136X", "64-68"},         // revolution number
      {1, 3, "0000S", "3-7"},            // satellite number
  };
  for (const Case& c : cases) {
    const std::string l1 = c.line == 1 ? Replace(kL1, c.col, c.text) : kL1;
    const std::string l2 = c.line == 2 ? Replace(kL2, c.col, c.text) : kL2;
    TleParseOptions o;
    o.line1_number = 10;
    const InputError e = Catch([&] { Tle::Parse(l1, l2, "", o); });
    EXPECT_EQ(e.column(), c.columns) << c.text << ": " << e.what();
    EXPECT_EQ(e.line(), static_cast<std::size_t>(9 + c.line)) << c.text;
    EXPECT_NE(e.message().find("expected"), std::string::npos) << e.message();
  }
}

TEST(Tle, BadExponentFields) {
  for (const std::string bad :
       {" 28098-x", " 28098 4", " 2809834", "+-2809-4", " 280984-", "        "}) {
    const InputError e = Catch([&] { Tle::Parse(Replace(kL1, 54, bad), kL2); });
    EXPECT_EQ(e.column(), "54-61") << "\"" << bad << "\": " << e.what();
    EXPECT_NE(e.message().find("B*"), std::string::npos);
  }
  const InputError e = Catch([&] { Tle::Parse(Replace(kL1, 45, " 00000*0"), kL2); });
  EXPECT_EQ(e.column(), "45-52");
}

TEST(Tle, SatelliteNumbersMustMatch) {
  const InputError e = Catch([&] { Tle::Parse(kL1, Replace(kL2, 3, "00006")); });
  EXPECT_EQ(e.column(), "3-7");
  EXPECT_NE(e.message().find("line 2"), std::string::npos);
  EXPECT_NE(e.message().find("does not match"), std::string::npos) << e.message();
}

TEST(Tle, StructuralErrors) {
  // Line number digit.
  EXPECT_EQ(Catch([&] { Tle::Parse(kL2, kL2); }).column(), "1");
  EXPECT_EQ(Catch([&] { Tle::Parse(kL1, kL1); }).column(), "1");
  // Shifted columns: a separator that is not blank.
  EXPECT_EQ(Catch([&] { Tle::Parse(Replace(kL1, 18, "7"), kL2); }).column(), "18");
  // Values out of range.
  EXPECT_EQ(Catch([&] { Tle::Parse(kL1, Replace(kL2, 9, "181.0000")); }).column(), "9-16");
  EXPECT_EQ(Catch([&] { Tle::Parse(kL1, Replace(kL2, 53, "00.00000000")); }).column(), "53-63");
  EXPECT_EQ(Catch([&] { Tle::Parse(Replace(kL1, 21, "000.50000000"), kL2); }).column(), "21-32");
}

TEST(Tle, ReadsTwoAndThreeLineSetsWithLineNumbers) {
  std::istringstream in("# comment\n\nVANGUARD 1\n" + kL1 + "\n" + kL2 + "\n" + kL1 + "\r\n" + kL2 +
                        "\r\n0 VANGUARD ONE\n" + kL1 + "\n" + kL2 + "\n");
  const std::vector<Tle> sets = ReadTleStream(in, "mixed.tle");
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets[0].name, "VANGUARD 1");
  EXPECT_EQ(sets[1].name, "");
  EXPECT_EQ(sets[2].name, "VANGUARD ONE");
  EXPECT_EQ(&SelectTle(sets, "VANGUARD ONE"), &sets[2]);
  EXPECT_EQ(&SelectTle(sets, "vanguard 1"), &sets[0]);
  EXPECT_EQ(SelectTle(sets, "5").satellite_number, 5);
  EXPECT_THROW(SelectTle(sets, "ISS"), InputError);
  EXPECT_THROW(SelectTle(sets, ""), InputError);  // several sets, none chosen

  std::string bad = kL2;
  bad[68] = bad[68] == '9' ? '0' : static_cast<char>(bad[68] + 1);
  std::istringstream in2("SAT A\n" + kL1 + "\n" + kL2 + "\nSAT B\n" + kL1 + "\n" + bad + "\n");
  const InputError e = Catch([&] { ReadTleStream(in2, "two.tle"); });
  EXPECT_EQ(e.file(), "two.tle");
  EXPECT_EQ(e.line(), 6u);
  EXPECT_EQ(e.column(), "69");
  EXPECT_NE(std::string(e.what()).find("two.tle:6:"), std::string::npos) << e.what();

  std::istringstream in3(kL1 + "\n");
  EXPECT_EQ(Catch([&] { ReadTleStream(in3, "x"); }).line(), 1u);
  std::istringstream in4("NAME\nOTHER NAME\n" + kL1 + "\n" + kL2 + "\n");
  EXPECT_EQ(Catch([&] { ReadTleStream(in4, "x"); }).line(), 2u);
  std::istringstream in5("\n# nothing\n");
  EXPECT_THROW(ReadTleStream(in5, "x"), InputError);
  EXPECT_THROW(ReadTleFile("/nonexistent/sat.tle"), InputError);
}

}  // namespace
}  // namespace magcal::orbit
