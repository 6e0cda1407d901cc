#include <gtest/gtest.h>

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
