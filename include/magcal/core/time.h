#pragma once
// UTC time: ISO 8601 strings, Unix seconds, Julian dates and decimal years.
// Leap seconds are not modelled: Unix time, like UTC in TLEs and in geomagnetic models, counts
// 86400 s per day (the convention of SGP4's verification set and of the IGRF/WMM software).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace magcal {

/// Seconds per day of Unix time and UTC as the models count it (no leap seconds): the one
/// definition (bins, drift rates in nT/day, Julian dates).
inline constexpr double kSecondsPerDay = 86400.0;

/// Days from 1970-01-01 to the given proleptic Gregorian date (negative before 1970). The
/// civil-from-days algorithm of H. Hinnant, "chrono-Compatible Low-Level Date Algorithms".
std::int64_t DaysFromCivil(int year, int month, int day);

/// Parses an ISO 8601 UTC instant to Unix seconds. Accepted: "YYYY-MM-DD",
/// "YYYY-MM-DDThh:mm", "YYYY-MM-DDThh:mm:ss[.fraction]", 'T' or one space between date and time,
/// optional "Z" or a "+hh:mm" / "-hh:mm" / "+hhmm" offset. Throws InputError (with `context` as the
/// file or flag name) if the text is not such an instant or a field is out of range.
double ParseIso8601Utc(std::string_view text, const std::string& context = {});

/// Parses a time cell: a plain number is seconds (Unix or relative); anything else is ISO 8601.
double ParseTimeSeconds(std::string_view text, const std::string& context = {});

/// Formats Unix seconds as "YYYY-MM-DDThh:mm:ss.fffZ" (0..9 decimals); beyond 0000..9999: %.17g.
std::string FormatIso8601Utc(double unix_s, int decimals = 3);

/// A Julian date split in two for precision: jd = day + fraction. `day` is a whole number plus
/// 0.5 (midnight), `fraction` lies in [0, 1).
struct JulianDate {
  double day = 0.0;
  double fraction = 0.0;
  double total() const { return day + fraction; }
};

/// Julian date (UTC) of a Unix time. 1970-01-01T00:00Z is JD 2440587.5.
JulianDate JulianDateFromUnix(double unix_s);
/// Unix seconds of a split Julian date.
double UnixFromJulianDate(const JulianDate& jd);

/// Decimal year of a Unix time, as geomagnetic models use it: year + elapsed / length of year,
/// with the year's length 365 or 366 days (e.g. 2025-07-02T12:00Z is 2025.5).
double DecimalYearFromUnix(double unix_s);
/// Parses a date as a decimal year: a plain number is the decimal year itself ("2010.92"),
/// anything else an ISO 8601 instant ("2010-12-01", "2010-12-01T06:00Z"; see ParseIso8601Utc).
/// Throws InputError naming `context`, `line` and `column` (as given) if it is neither, or if the
/// number is not finite.
double ParseDecimalYear(std::string_view text, const std::string& context = {},
                        std::size_t line = 0, const std::string& column = {});
/// Unix seconds of a decimal year (inverse of DecimalYearFromUnix).
double UnixFromDecimalYear(double year);

}  // namespace magcal
