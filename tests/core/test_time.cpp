#include <gtest/gtest.h>

#include <limits>

#include "magcal/core/error.h"
#include "magcal/core/time.h"

namespace magcal {
namespace {

TEST(Time, J2000IsJulianDate2451545) {
  // J2000.0 = 2000-01-01T12:00:00 = JD 2451545.0 (by definition; Unix 946728000).
  const double t = ParseIso8601Utc("2000-01-01T12:00:00Z");
  EXPECT_EQ(t, 946728000.0);
  EXPECT_DOUBLE_EQ(JulianDateFromUnix(t).total(), 2451545.0);
  EXPECT_DOUBLE_EQ(UnixFromJulianDate(JulianDateFromUnix(t)), t);
}

TEST(Time, ParsesVariants) {
  EXPECT_EQ(ParseIso8601Utc("1970-01-01"), 0.0);
  EXPECT_EQ(ParseIso8601Utc("2010-12-01 00:00"), 1291161600.0);
  EXPECT_EQ(ParseIso8601Utc("2010-12-01T01:00:00+01:00"), 1291161600.0);
  EXPECT_EQ(ParseIso8601Utc("2010-11-30T19:00:00-0500"), 1291161600.0);
  EXPECT_NEAR(ParseIso8601Utc("2010-12-01T00:00:00.25Z"), 1291161600.25, 1e-6);
  EXPECT_EQ(ParseIso8601Utc("2024-02-29T00:00:00Z"), 1709164800.0);
  EXPECT_EQ(ParseTimeSeconds("12.5"), 12.5);
}

TEST(Time, RejectsMalformed) {
  EXPECT_THROW(ParseIso8601Utc("2023-02-29"), InputError);
  EXPECT_THROW(ParseIso8601Utc("2023-13-01"), InputError);
  EXPECT_THROW(ParseIso8601Utc("2023-01-01T25:00"), InputError);
  EXPECT_THROW(ParseIso8601Utc("yesterday"), InputError);
  EXPECT_THROW(ParseIso8601Utc("2023-01-01T10:00:00Zjunk"), InputError);
  try {
    ParseTimeSeconds("12:00", "pass.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "pass.csv");
  }
}

TEST(Time, FormatRoundTrip) {
  EXPECT_EQ(FormatIso8601Utc(1291161600.25), "2010-12-01T00:00:00.250Z");
  EXPECT_EQ(FormatIso8601Utc(59.9996, 3), "1970-01-01T00:01:00.000Z");
  EXPECT_EQ(FormatIso8601Utc(-1.0, 0), "1969-12-31T23:59:59Z");
  for (double t : {0.0, 951782400.5, 1735689600.125, 4102444799.0}) {
    EXPECT_NEAR(ParseIso8601Utc(FormatIso8601Utc(t, 6)), t, 1e-6);
  }
}

TEST(Time, DecimalYear) {
  EXPECT_DOUBLE_EQ(DecimalYearFromUnix(ParseIso8601Utc("2025-01-01")), 2025.0);
  // 2025 has 365 days: 2025-07-02T12:00 is day 182.5, i.e. 2025.5.
  EXPECT_DOUBLE_EQ(DecimalYearFromUnix(ParseIso8601Utc("2025-07-02T12:00:00Z")), 2025.5);
  // 2024 is a leap year: 2024-07-02T00:00 is day 183 of 366.
  EXPECT_DOUBLE_EQ(DecimalYearFromUnix(ParseIso8601Utc("2024-07-02")), 2024.5);
  EXPECT_NEAR(UnixFromDecimalYear(2027.5), ParseIso8601Utc("2027-07-02T12:00:00Z"), 1e-6);
}

}  // namespace
}  // namespace magcal

namespace magcal {
namespace {

// Times beyond four-digit years (and NaN/Inf) print as the plain number of seconds, which reads
// back; no cast overflows on the way (UBSan aborted on float-cast-overflow here).
TEST(Time, FormatOutsideFourDigitYearsGivesPlainSecondsThatReadBack) {
  for (double t : {1e300, -1e300, 1e20, -1e20, 253402300800.0, -62167219200.5,
                   std::numeric_limits<double>::max(), std::numeric_limits<double>::lowest()}) {
    const std::string s = FormatIso8601Utc(t, 9);
    EXPECT_EQ(ParseTimeSeconds(s), t) << s;
  }
  EXPECT_EQ(FormatIso8601Utc(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(FormatIso8601Utc(std::numeric_limits<double>::infinity()), "inf");
  // The last and first instants that have a four-digit year still format as ISO 8601.
  EXPECT_EQ(FormatIso8601Utc(253402300799.0, 0), "9999-12-31T23:59:59Z");
  EXPECT_EQ(FormatIso8601Utc(-62167219200.0, 0), "0000-01-01T00:00:00Z");
  // Decimal years far outside the calendar stay finite and monotonic instead of overflowing.
  EXPECT_GT(DecimalYearFromUnix(1e300), 1e290);
  EXPECT_LT(DecimalYearFromUnix(-1e300), -1e290);
  EXPECT_GT(UnixFromDecimalYear(1e300), 1e300);
  EXPECT_NEAR(DecimalYearFromUnix(UnixFromDecimalYear(2025.5)), 2025.5, 1e-12);
}

}  // namespace
}  // namespace magcal
