// TLE parsing and validation (format: Spacetrack Report #3; Vallado et al. 2006, AIAA 2006-6753).
#include "magcal/orbit/tle.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>

#include "magcal/core/angles.h"
#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"
#include "magcal/core/text.h"

namespace magcal::orbit {
namespace {

std::string_view TrimRight(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

/// Reports errors for one line of a set.
class LineContext {
 public:
  LineContext(const TleParseOptions& o, int which, std::string_view text)
      : options_(o), which_(which), text_(text) {}

  [[noreturn]] void Fail(int first_col, int last_col, const std::string& what) const {
    std::string cols = std::to_string(first_col);
    if (last_col != first_col) cols += "-" + std::to_string(last_col);
    std::size_t line = 0;
    if (options_.line1_number != 0) line = options_.line1_number + (which_ - 1);
    throw InputError("TLE line " + std::to_string(which_) + ": " + what, options_.file, line, cols);
  }

  /// Columns first..last (1-based, inclusive).
  std::string_view Field(int first_col, int last_col) const {
    return text_.substr(static_cast<std::size_t>(first_col - 1),
                        static_cast<std::size_t>(last_col - first_col + 1));
  }

  std::string Quoted(int first_col, int last_col) const {
    return Excerpt(Field(first_col, last_col), 80);
  }

  void ExpectBlank(int col) const {
    if (text_[static_cast<std::size_t>(col - 1)] != ' ')
      Fail(col, col,
           "expected a blank separator, found '" +
               std::string(1, text_[static_cast<std::size_t>(col - 1)]) +
               "' (are the columns shifted?)");
  }

  /// Unsigned integer, right-aligned, blanks allowed before it; a blank field is `blank_value`
  /// if `optional`, else an error.
  int UnsignedInt(int first_col, int last_col, const char* what, bool optional) const {
    const std::string_view f = TrimSpace(Field(first_col, last_col));
    if (f.empty()) {
      if (optional) return 0;
      Fail(first_col, last_col, std::string(what) + ": expected digits, found a blank field");
    }
    int value = 0;
    for (char c : f) {
      if (!IsDigit(c))
        Fail(first_col, last_col,
             std::string(what) + ": expected digits only, found " + Quoted(first_col, last_col));
      value = value * 10 + (c - '0');
    }
    return value;
  }

  /// Decimal number "[sign]digits[.digits]" or "[sign].digits", blanks around it allowed.
  double Decimal(int first_col, int last_col, const char* what) const {
    const std::string_view f = TrimSpace(Field(first_col, last_col));
    std::size_t i = 0;
    if (i < f.size() && (f[i] == '+' || f[i] == '-')) ++i;
    int digits = 0, points = 0;
    for (; i < f.size(); ++i) {
      if (IsDigit(f[i])) {
        ++digits;
      } else if (f[i] == '.' && points == 0) {
        ++points;
      } else {
        Fail(first_col, last_col,
             std::string(what) + ": expected a decimal number, found " +
                 Quoted(first_col, last_col));
      }
    }
    if (digits == 0)
      Fail(first_col, last_col,
           std::string(what) + ": expected a decimal number, found " + Quoted(first_col, last_col));
    return std::strtod(std::string(f).c_str(), nullptr);
  }

  /// Implied-decimal field with exponent, "[sign]ddddd[sign]d" = sign * 0.ddddd * 10^(sign d)
  /// (e.g. " 28098-4" = 0.28098e-4, "-13525-3" = -0.13525e-3). Blanks before it are allowed.
  double ImpliedDecimalExponent(int first_col, int last_col, const char* what) const {
    const std::string_view f = TrimSpace(Field(first_col, last_col));
    const std::string expect = std::string(what) +
                               ": expected [sign]ddddd[sign]d (implied leading decimal point and "
                               "a power of ten, e.g. \" 12345-4\"), found " +
                               Quoted(first_col, last_col);
    std::size_t i = 0;
    double sign = 1.0;
    if (i < f.size() && (f[i] == '+' || f[i] == '-')) sign = (f[i++] == '-') ? -1.0 : 1.0;
    const std::size_t mantissa_begin = i;
    while (i < f.size() && IsDigit(f[i])) ++i;
    const std::size_t mantissa_digits = i - mantissa_begin;
    if (mantissa_digits == 0 || mantissa_digits > 5) Fail(first_col, last_col, expect);
    // Exponent: a sign and one digit. "+0"/"-0" both mean 10^0.
    if (f.size() - i != 2 || (f[i] != '+' && f[i] != '-') || !IsDigit(f[i + 1]))
      Fail(first_col, last_col, expect);
    double mantissa = 0.0;
    for (std::size_t k = mantissa_begin; k < mantissa_begin + mantissa_digits; ++k)
      mantissa = mantissa * 10.0 + (f[k] - '0');
    mantissa /= std::pow(10.0, static_cast<double>(mantissa_digits));
    const int exponent = (f[i] == '-' ? -1 : 1) * (f[i + 1] - '0');
    return sign * mantissa * std::pow(10.0, exponent);
  }

  /// Satellite number in columns 3-7: five digits (blanks before allowed) or alpha-5.
  int SatelliteNumber() const {
    const std::string_view f = Field(3, 7);
    const char c0 = f[0];
    if (std::isupper(static_cast<unsigned char>(c0)) && c0 != 'I' && c0 != 'O') {
      // Alpha-5: A=10, ..., H=17, J=18, ..., N=22, P=23, ..., Z=33; then four digits.
      int lead = 10 + (c0 - 'A');
      if (c0 > 'I') --lead;
      if (c0 > 'O') --lead;
      for (char c : f.substr(1))
        if (!IsDigit(c))
          Fail(3, 7,
               "satellite number: expected five digits or alpha-5 (a letter then four digits), "
               "found " +
                   Quoted(3, 7));
      return lead * 10000 + std::atoi(std::string(f.substr(1)).c_str());
    }
    return UnsignedInt(3, 7, "satellite number", false);
  }

  /// Angle in degrees in [0, 360], returned in radians.
  double AngleRad(int first_col, int last_col, const char* what, double max_deg) const {
    const double deg = Decimal(first_col, last_col, what);
    if (!(deg >= 0.0 && deg <= max_deg))
      Fail(first_col, last_col,
           std::string(what) + ": expected degrees in [0, " + std::to_string(int(max_deg)) +
               "], found " + Quoted(first_col, last_col));
    return deg * kRadPerDeg;
  }

  void CheckChecksum() const {
    const char c = text_[68];
    if (!IsDigit(c)) Fail(69, 69, "checksum: expected a digit, found '" + std::string(1, c) + "'");
    const int expected = TleChecksum(text_);
    if (c - '0' != expected)
      Fail(69, 69,
           "checksum mismatch: column 69 says " + std::string(1, c) +
               ", the digits of columns 1-68 give " + std::to_string(expected) +
               " (a corrupted or hand-edited line)");
  }

 private:
  const TleParseOptions& options_;
  int which_;
  std::string_view text_;
};

std::string_view PrepareLine(std::string_view raw, int which, const TleParseOptions& options) {
  std::string_view line = TrimRight(raw);
  LineContext ctx(options, which, line);
  if (line.size() < 69 || (line.size() > 69 && !options.allow_trailing_text)) {
    // Report the first column that is missing or extra.
    const int col = line.size() < 69 ? static_cast<int>(line.size()) + 1 : 70;
    const int last = line.size() < 69 ? 69 : static_cast<int>(line.size());
    throw InputError("TLE line " + std::to_string(which) + ": expected 69 characters, found " +
                         std::to_string(line.size()),
                     options.file, options.line1_number ? options.line1_number + (which - 1) : 0,
                     std::to_string(col) + "-" + std::to_string(last));
  }
  line = line.substr(0, 69);
  if (line[0] != '0' + which)
    ctx.Fail(1, 1,
             "expected the line number '" + std::to_string(which) + "', found '" +
                 std::string(1, line[0]) + "'");
  return line;
}

}  // namespace

int TleChecksum(std::string_view line) {
  int sum = 0;
  const std::size_t n = std::min<std::size_t>(line.size(), 68);
  for (std::size_t i = 0; i < n; ++i) {
    if (IsDigit(line[i])) sum += line[i] - '0';
    if (line[i] == '-') sum += 1;
  }
  return sum % 10;
}

Tle Tle::Parse(std::string_view line1_raw, std::string_view line2_raw, std::string name,
               const TleParseOptions& options) {
  const std::string_view l1 = PrepareLine(line1_raw, 1, options);
  const std::string_view l2 = PrepareLine(line2_raw, 2, options);
  const LineContext c1(options, 1, l1), c2(options, 2, l2);

  Tle t;
  t.name = std::string(TrimSpace(name));
  if (t.name.size() >= 2 && t.name[0] == '0' && t.name[1] == ' ')
    t.name = std::string(TrimSpace(t.name.substr(2)));
  t.line1 = std::string(TrimRight(line1_raw));
  t.line2 = std::string(TrimRight(line2_raw));

  // Line 1.
  for (int col : {2, 9, 18, 33, 44, 53, 62, 64}) c1.ExpectBlank(col);
  t.satellite_number = c1.SatelliteNumber();
  t.classification = l1[7];
  if (t.classification != 'U' && t.classification != 'C' && t.classification != 'S' &&
      t.classification != ' ')
    c1.Fail(8, 8,
            "classification: expected 'U', 'C', 'S' or a blank, found '" +
                std::string(1, t.classification) + "'");
  t.international_designator = std::string(TrimSpace(c1.Field(10, 17)));
  const int yy = c1.UnsignedInt(19, 20, "epoch year", false);
  if (!IsDigit(l1[18]) || !IsDigit(l1[19]))
    c1.Fail(19, 20, "epoch year: expected two digits, found " + c1.Quoted(19, 20));
  t.epoch_year = yy < 57 ? 2000 + yy : 1900 + yy;
  t.epoch_day_of_year = c1.Decimal(21, 32, "epoch day of year");
  // The fraction of the day from its own digits (exact to 1e-16 d, not 179.x - 179).
  double day_fraction = 0.0;
  {
    const std::string_view f = TrimSpace(c1.Field(21, 32));
    const std::size_t point = f.find('.');
    if (point != std::string_view::npos)
      day_fraction = std::strtod(("0" + std::string(f.substr(point))).c_str(), nullptr);
  }
  const bool leap = (t.epoch_year % 4 == 0 && t.epoch_year % 100 != 0) || t.epoch_year % 400 == 0;
  if (!(t.epoch_day_of_year >= 1.0 && t.epoch_day_of_year < (leap ? 367.0 : 366.0)))
    c1.Fail(21, 32,
            "epoch day of year: expected a value in [1, " + std::string(leap ? "367" : "366") +
                "), found " + c1.Quoted(21, 32));
  t.mean_motion_dot_rev_day2 = c1.Decimal(34, 43, "first derivative of mean motion");
  t.mean_motion_ddot_rev_day3 =
      c1.ImpliedDecimalExponent(45, 52, "second derivative of mean motion");
  t.bstar_per_earth_radii = c1.ImpliedDecimalExponent(54, 61, "B* drag term");
  t.ephemeris_type = c1.UnsignedInt(63, 63, "ephemeris type", true);
  t.element_set_number = c1.UnsignedInt(65, 68, "element set number", true);
  if (options.verify_checksum) c1.CheckChecksum();

  // Line 2.
  for (int col : {2, 8, 17, 26, 34, 43, 52}) c2.ExpectBlank(col);
  const int sat2 = c2.SatelliteNumber();
  if (sat2 != t.satellite_number)
    c2.Fail(3, 7,
            "satellite number " + c2.Quoted(3, 7) + " does not match line 1's " + c1.Quoted(3, 7) +
                " (lines from different sets?)");
  t.inclination_rad = c2.AngleRad(9, 16, "inclination", 180.0);
  t.raan_rad = c2.AngleRad(18, 25, "right ascension of the ascending node", 360.0);
  {
    const std::string_view f = c2.Field(27, 33);
    const std::string_view digits = TrimSpace(f);
    if (digits.empty() || !std::all_of(digits.begin(), digits.end(), IsDigit))
      c2.Fail(27, 33,
              "eccentricity: expected 7 digits (implied leading decimal point), found " +
                  c2.Quoted(27, 33));
    t.eccentricity = std::strtod(
        ("0." + std::string(f.size() - digits.size(), '0') + std::string(digits)).c_str(), nullptr);
  }
  t.arg_perigee_rad = c2.AngleRad(35, 42, "argument of perigee", 360.0);
  t.mean_anomaly_rad = c2.AngleRad(44, 51, "mean anomaly", 360.0);
  t.mean_motion_rev_day = c2.Decimal(53, 63, "mean motion");
  if (!(t.mean_motion_rev_day > 0.0))
    c2.Fail(53, 63,
            "mean motion: expected a positive number of revolutions per day, found " +
                c2.Quoted(53, 63));
  t.revolution_number = c2.UnsignedInt(64, 68, "revolution number", true);
  if (options.verify_checksum) c2.CheckChecksum();

  // Epoch: 1 January 0h of the year is day 1.0. Split Julian date keeps the day fraction exact.
  const double jd_jan1 = 2440587.5 + static_cast<double>(DaysFromCivil(t.epoch_year, 1, 1));
  const double whole_days = std::floor(t.epoch_day_of_year);
  t.epoch_jd.day = jd_jan1 + (whole_days - 1.0);
  t.epoch_jd.fraction = day_fraction;
  t.epoch_unix_s = UnixFromJulianDate(t.epoch_jd);
  return t;
}

namespace {
constexpr std::size_t kMaxTleLineBytes = 4096;  // a TLE line has 69 characters
}  // namespace

std::vector<Tle> ReadTleStream(std::istream& in, const std::string& source,
                               const TleParseOptions& options) {
  // At most kMaxTleFileBytes, in one pass (a FIFO works; /dev/zero is refused, not read forever).
  std::string text;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    const std::size_t got = static_cast<std::size_t>(in.gcount());
    if (got > kMaxTleFileBytes - text.size()) {
      throw InputError("the TLE file is larger than the limit of " + ByteSize(kMaxTleFileBytes),
                       source);
    }
    text.append(buf, got);
  }
  if (in.bad()) throw InputError("cannot read the TLE file", source);
  CheckLineLengths(text, kMaxTleLineBytes, source);
  std::vector<std::string> lines;
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    lines.emplace_back(text, start, end - start);
    start = end + 1;
  }
  std::vector<Tle> sets;
  std::string pending_name;
  std::size_t pending_name_line = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = TrimRight(lines[i]);
    if (TrimSpace(line).empty() || line.front() == '#') continue;
    const std::size_t number = i + 1;
    if (line.size() >= 2 && line[0] == '1' && line[1] == ' ') {
      // Line 2 is the next non-blank line.
      std::size_t j = i + 1;
      while (j < lines.size() && TrimSpace(lines[j]).empty()) ++j;
      if (j >= lines.size())
        throw InputError("TLE line 1 of satellite " + Excerpt(TrimSpace(line.substr(2, 5))) +
                             " is not followed by line 2 (end of file)",
                         source, number);
      if (j != i + 1) throw InputError("blank line between TLE line 1 and line 2", source, i + 2);
      TleParseOptions o = options;
      o.file = source;
      o.line1_number = number;
      sets.push_back(Tle::Parse(lines[i], lines[j], pending_name, o));
      pending_name.clear();
      i = j;
      continue;
    }
    if (line.size() >= 2 && line[0] == '2' && line[1] == ' ')
      throw InputError("TLE line 2 without a line 1 before it", source, number, "1");
    if (!pending_name.empty())
      throw InputError("expected TLE line 1 (starting \"1 \") after the name line " +
                           Excerpt(pending_name) + " (line " + std::to_string(pending_name_line) +
                           "), found another text line",
                       source, number, "1");
    pending_name = std::string(TrimSpace(line));
    pending_name_line = number;
  }
  if (!pending_name.empty())
    throw InputError("name line " + Excerpt(pending_name) + " is not followed by a TLE", source,
                     pending_name_line);
  if (sets.empty()) throw InputError("no TLE found", source);
  return sets;
}

std::vector<Tle> ReadTleFile(const std::string& path, const TleParseOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open the TLE file", path);
  return ReadTleStream(in, path, options);
}

const Tle& SelectTle(const std::vector<Tle>& sets, const std::string& name_or_number,
                     const std::string& context) {
  const std::string key(TrimSpace(name_or_number));
  if (sets.empty()) throw InputError("no TLE to select from", context);
  if (key.empty()) {
    if (sets.size() == 1) return sets.front();
    throw InputError("the TLE file holds " + std::to_string(sets.size()) +
                         " sets: choose one by name or satellite number",
                     context);
  }
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const bool numeric = std::all_of(key.begin(), key.end(), IsDigit);
  const Tle* best = nullptr;
  for (int pass = 0; pass < 2 && best == nullptr; ++pass) {
    for (const Tle& t : sets) {
      bool match;
      if (numeric) {
        match = pass == 0 && t.satellite_number == std::atoi(key.c_str());
      } else {
        match = pass == 0 ? t.name == key : lower(t.name) == lower(key);
      }
      if (match && (best == nullptr || t.epoch_unix_s > best->epoch_unix_s)) best = &t;
    }
  }
  if (best == nullptr)
    throw InputError(
        "no TLE with " + std::string(numeric ? "satellite number " : "name ") + Excerpt(key),
        context);
  return *best;
}

}  // namespace magcal::orbit
