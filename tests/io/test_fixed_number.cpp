// AppendFixed against std::to_chars (through AppendNumber), the independent truth it must match
// byte for byte: random doubles of every magnitude, exact ties at the last decimal (rounded half
// to even), signed zeros, subnormals, and the values it hands back to to_chars.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "magcal/io/csv_writer.h"
#include "magcal/io/fixed_number.h"

namespace magcal::io {
namespace {

std::string Fixed(double v, int d) {
  std::string s;
  AppendFixed(&s, v, d);
  return s;
}
std::string ToChars(double v, int d) {
  std::string s;
  AppendNumber(&s, v, d);
  return s;
}

TEST(AppendFixed, EqualsToCharsOnRandomDoublesOfEveryMagnitude) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-40, 66);
  for (int i = 0; i < 200000; ++i) {
    const double v = std::ldexp(mantissa(rng), exponent(rng));
    const int d = i % 13;
    ASSERT_EQ(Fixed(v, d), ToChars(v, d)) << v << " decimals " << d;
  }
  // Raw bit patterns: every exponent, all mantissas.
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    ASSERT_EQ(Fixed(v, 3), ToChars(v, 3)) << v;
  }
}

TEST(AppendFixed, RoundsExactTiesHalfToEvenAsToChars) {
  // k / 2^j with j <= 12 is exact; at d decimals some are exact ties (e.g. 0.0625 at 3).
  for (int d = 0; d <= 6; ++d) {
    for (int j = 1; j <= 12; ++j) {
      for (int k = -3000; k <= 3000; ++k) {
        const double v = std::ldexp(static_cast<double>(k), -j);
        ASSERT_EQ(Fixed(v, d), ToChars(v, d)) << v << " decimals " << d;
      }
    }
  }
  EXPECT_EQ(Fixed(0.0625, 3), "0.062");
  EXPECT_EQ(Fixed(0.1875, 3), "0.188");
  EXPECT_EQ(Fixed(2.5, 0), "2");
  EXPECT_EQ(Fixed(-3.5, 0), "-4");
}

TEST(AppendFixed, SignedZerosSubnormalsAndFallbacks) {
  const double lo = std::numeric_limits<double>::denorm_min();
  for (const double v : {0.0, -0.0, -0.0004, 0.0005, lo, -lo, 1e-300, 4503599627370495.5,
                         4503599627370496.0, 1.8e16, -2e19, 1e300, 123456789.123456789}) {
    for (int d = 0; d <= 12; ++d) EXPECT_EQ(Fixed(v, d), ToChars(v, d)) << v << " " << d;
  }
  EXPECT_EQ(Fixed(-0.0, 3), "-0.000");
  EXPECT_EQ(Fixed(std::numeric_limits<double>::quiet_NaN(), 3), "nan");
  EXPECT_EQ(Fixed(std::numeric_limits<double>::infinity(), 3), "nan");
  EXPECT_EQ(Fixed(1.25, -1), "1.25");  // outside 0..12: AppendNumber's shortest form
  std::string s = "a,";
  AppendFixed(&s, 12.3456, 2);
  EXPECT_EQ(s, "a,12.35");  // appends
}

}  // namespace
}  // namespace magcal::io
