#include "magcal/core/time.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"

namespace magcal {
namespace {

constexpr double kUnixEpochJd = 2440587.5;
// 0000-01-01T00:00:00Z and 10000-01-01T00:00:00Z: the range of four-digit years.
constexpr double kMinIsoUnix_s = -62167219200.0;
constexpr double kMaxIsoUnix_s = 253402300800.0;
// Calendar arithmetic (days and years as integers) is exact and in range within +-1e15 s.
constexpr double kMaxCalendarUnix_s = 1e15;
constexpr double kSecondsPerJulianYear = 365.25 * kSecondsPerDay;

bool IsLeap(int y) { return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0; }

int DaysInMonth(int y, int m) {
  static const int kDays[] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return (m == 2 && IsLeap(y)) ? 29 : kDays[m - 1];
}

// Reads exactly `width` decimal digits at text[pos]; false if they are not all digits.
bool ReadDigits(std::string_view text, std::size_t pos, std::size_t width, int* value) {
  if (pos + width > text.size()) return false;
  int v = 0;
  for (std::size_t i = pos; i < pos + width; ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    v = v * 10 + (text[i] - '0');
  }
  *value = v;
  return true;
}

void CivilFromDays(std::int64_t z, int* year, int* month, int* day) {
  // Hinnant's civil_from_days.
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const unsigned doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t y = static_cast<std::int64_t>(yoe) + era * 400;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  const unsigned d = doy - (153 * mp + 2) / 5 + 1;
  const unsigned m = mp < 10 ? mp + 3 : mp - 9;
  *year = static_cast<int>(y + (m <= 2));
  *month = static_cast<int>(m);
  *day = static_cast<int>(d);
}

}  // namespace

std::int64_t DaysFromCivil(int year, int month, int day) {
  const std::int64_t y = static_cast<std::int64_t>(year) - (month <= 2);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned mp = static_cast<unsigned>(month > 2 ? month - 3 : month + 9);
  const unsigned doy = (153 * mp + 2) / 5 + static_cast<unsigned>(day) - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

double ParseIso8601Utc(std::string_view text, const std::string& context) {
  auto fail = [&](const std::string& why) -> double {
    throw InputError(Excerpt(text) + " is not an ISO 8601 UTC time (" + why +
                         "; expected e.g. 2010-12-01T12:00:00Z)",
                     context);
  };
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  if (!ReadDigits(text, 0, 4, &year) || text.size() < 10 || text[4] != '-' ||
      !ReadDigits(text, 5, 2, &month) || text[7] != '-' || !ReadDigits(text, 8, 2, &day)) {
    return fail("date must be YYYY-MM-DD");
  }
  if (month < 1 || month > 12) return fail("month out of range");
  if (day < 1 || day > DaysInMonth(year, month)) return fail("day out of range");
  std::size_t pos = 10;
  double fraction = 0.0;
  double offset_s = 0.0;
  if (pos < text.size()) {
    if (text[pos] != 'T' && text[pos] != 't' && text[pos] != ' ') {
      return fail("date and time must be separated by 'T'");
    }
    ++pos;
    if (!ReadDigits(text, pos, 2, &hour) || pos + 2 >= text.size() || text[pos + 2] != ':' ||
        !ReadDigits(text, pos + 3, 2, &minute)) {
      return fail("time must be hh:mm[:ss]");
    }
    pos += 5;
    if (pos < text.size() && text[pos] == ':') {
      if (!ReadDigits(text, pos + 1, 2, &second)) return fail("seconds must be two digits");
      pos += 3;
      if (pos < text.size() && (text[pos] == '.' || text[pos] == ',')) {
        std::size_t end = pos + 1;
        double scale = 0.1;
        while (end < text.size() && text[end] >= '0' && text[end] <= '9') {
          fraction += (text[end] - '0') * scale;
          scale *= 0.1;
          ++end;
        }
        if (end == pos + 1) return fail("no digits after the decimal point");
        pos = end;
      }
    }
    if (hour > 23 || minute > 59 || second > 60) return fail("time of day out of range");
    if (pos < text.size()) {
      const char z = text[pos];
      if ((z == 'Z' || z == 'z') && pos + 1 == text.size()) {
        pos += 1;
      } else if (z == '+' || z == '-') {
        int oh = 0, om = 0;
        const std::string_view rest = text.substr(pos + 1);
        bool ok = false;
        if (rest.size() == 5 && rest[2] == ':') {
          ok = ReadDigits(rest, 0, 2, &oh) && ReadDigits(rest, 3, 2, &om);
        } else if (rest.size() == 4) {
          ok = ReadDigits(rest, 0, 2, &oh) && ReadDigits(rest, 2, 2, &om);
        } else if (rest.size() == 2) {
          ok = ReadDigits(rest, 0, 2, &oh);
        }
        if (!ok || oh > 23 || om > 59) return fail("bad UTC offset");
        offset_s = (z == '+' ? 1.0 : -1.0) * (oh * 3600.0 + om * 60.0);
        pos = text.size();
      } else {
        return fail("unexpected characters after the time");
      }
    }
  }
  if (pos != text.size()) return fail("unexpected trailing characters");
  const double days = static_cast<double>(DaysFromCivil(year, month, day));
  return days * kSecondsPerDay + hour * 3600.0 + minute * 60.0 + second + fraction - offset_s;
}

double ParseTimeSeconds(std::string_view text, const std::string& context) {
  std::string_view t = text;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t' || t.back() == '\r'))
    t.remove_suffix(1);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (ec == std::errc() && ptr == t.data() + t.size() && !t.empty()) {
    if (!std::isfinite(value)) throw InputError("time " + Excerpt(t) + " is not finite", context);
    return value;
  }
  return ParseIso8601Utc(t, context);
}

double ParseDecimalYear(std::string_view text, const std::string& context, std::size_t line,
                        const std::string& column) {
  std::string_view t = text;
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t' || t.back() == '\r'))
    t.remove_suffix(1);
  double year = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), year);
  if (ec == std::errc() && ptr == t.data() + t.size() && !t.empty()) {
    if (!std::isfinite(year)) throw InputError("the year is not finite", context, line, column);
    return year;
  }
  try {
    return DecimalYearFromUnix(ParseIso8601Utc(t, context));
  } catch (const InputError&) {
    throw InputError("'" + std::string(text) + "' is neither a decimal year nor an ISO 8601 date",
                     context, line, column);
  }
}

std::string FormatIso8601Utc(double unix_s, int decimals) {
  if (decimals < 0) decimals = 0;
  if (decimals > 9) decimals = 9;
  // Beyond four-digit years (and for NaN/Inf) there is no ISO 8601 basic form: the plain number
  // of seconds, which ParseTimeSeconds reads back. The bounds keep every cast below in range.
  if (!(unix_s >= kMinIsoUnix_s && unix_s < kMaxIsoUnix_s)) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", unix_s);
    return buf;
  }
  const double scale = std::pow(10.0, decimals);
  // Round once, at the last printed digit, so 59.9996 s never prints as "60.000".
  const double ticks = std::round(unix_s * scale);
  const double whole_s = std::floor(ticks / scale);
  const long long frac = static_cast<long long>(ticks - whole_s * scale);
  const std::int64_t days = static_cast<std::int64_t>(std::floor(whole_s / kSecondsPerDay));
  const long long sod =
      static_cast<long long>(whole_s - static_cast<double>(days) * kSecondsPerDay);
  int y, m, d;
  CivilFromDays(days, &y, &m, &d);
  char buf[64];
  if (decimals == 0) {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02lld:%02lld:%02lldZ", y, m, d, sod / 3600,
                  (sod / 60) % 60, sod % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02lld:%02lld:%02lld.%0*lldZ", y, m, d,
                  sod / 3600, (sod / 60) % 60, sod % 60, decimals, frac);
  }
  return buf;
}

JulianDate JulianDateFromUnix(double unix_s) {
  const double days = unix_s / kSecondsPerDay;
  const double whole = std::floor(days);
  JulianDate jd;
  jd.day = kUnixEpochJd + whole;
  jd.fraction = (unix_s - whole * kSecondsPerDay) / kSecondsPerDay;
  return jd;
}

double UnixFromJulianDate(const JulianDate& jd) {
  return ((jd.day - kUnixEpochJd) + jd.fraction) * kSecondsPerDay;
}

double DecimalYearFromUnix(double unix_s) {
  if (!(std::abs(unix_s) <= kMaxCalendarUnix_s)) return 1970.0 + unix_s / kSecondsPerJulianYear;
  const std::int64_t days = static_cast<std::int64_t>(std::floor(unix_s / kSecondsPerDay));
  int y, m, d;
  CivilFromDays(days, &y, &m, &d);
  const double start = static_cast<double>(DaysFromCivil(y, 1, 1)) * kSecondsPerDay;
  const double length = (IsLeap(y) ? 366.0 : 365.0) * kSecondsPerDay;
  return y + (unix_s - start) / length;
}

double UnixFromDecimalYear(double year) {
  if (!(std::abs(year - 1970.0) <= kMaxCalendarUnix_s / kSecondsPerJulianYear)) {
    return (year - 1970.0) * kSecondsPerJulianYear;
  }
  const int y = static_cast<int>(std::floor(year));
  const double start = static_cast<double>(DaysFromCivil(y, 1, 1)) * kSecondsPerDay;
  const double length = (IsLeap(y) ? 366.0 : 365.0) * kSecondsPerDay;
  return start + (year - y) * length;
}

}  // namespace magcal
