#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "magcal/core/format.h"

namespace magcal {
namespace {

TEST(Format, SignificantAndFixedFollowPrintf) {
  EXPECT_EQ(FormatSignificant(48512.3, 4), "4.851e+04");
  EXPECT_EQ(FormatSignificant(48512.3), "48512.3");
  EXPECT_EQ(FormatSignificant(0.25), "0.25");
  EXPECT_EQ(FormatSignificant(1e5, 4), "1e+05");
  EXPECT_EQ(FormatSignificant(2.0, 0), "2");  // clamped to one digit
  EXPECT_EQ(FormatFixed(70.46, 1), "70.5");
  EXPECT_EQ(FormatFixed(-0.4, 0), "-0");
  EXPECT_EQ(FormatFixed(3.0, 2), "3.00");
  // Wider than any fixed buffer: 1e308 has 309 integer digits.
  EXPECT_EQ(FormatFixed(1e308, 3).size(), 309u + 4u);
  EXPECT_EQ(FormatFixed(std::numeric_limits<double>::quiet_NaN(), 1), "nan");
}

TEST(Format, ShortestReadsBackExactly) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::uint64_t> bits;
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t b = bits(rng);
    double v;
    std::memcpy(&v, &b, sizeof v);
    if (!std::isfinite(v)) continue;
    const std::string s = FormatShortest(v);
    double back = 0;
    std::from_chars(s.data(), s.data() + s.size(), back);
    ASSERT_EQ(back, v) << s;
    ++checked;
  }
  EXPECT_GT(checked, 19000);
  EXPECT_EQ(FormatShortest(0.1), "0.1");
  EXPECT_EQ(FormatShortest(48500.0), "48500");
  EXPECT_EQ(FormatShortest(-std::numeric_limits<double>::infinity()), "-inf");
}

}  // namespace
}  // namespace magcal
