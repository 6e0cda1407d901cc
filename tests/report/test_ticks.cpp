#include <gtest/gtest.h>

#include <cmath>

#include "magcal/report/ticks.h"

namespace magcal::report {
namespace {

// The step is 1, 2 or 5 times a power of ten.
bool IsOneTwoFive(double step) {
  const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
  return std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
         std::abs(mantissa - 5) < 1e-9;
}

TEST(NiceTicks, StepsAreOneTwoFiveAndTicksLieInsideTheInterval) {
  const double intervals[][2] = {{0, 1},           {-3.7, 12.2}, {22000, 45000},
                                 {0.0013, 0.0049}, {-90, 90},    {1e6, 1e6 + 3}};
  for (const auto& iv : intervals) {
    const TickSet t = NiceTicks(iv[0], iv[1], 6);
    ASSERT_FALSE(t.positions.empty()) << iv[0] << " " << iv[1];
    EXPECT_TRUE(IsOneTwoFive(t.step)) << t.step;
    EXPECT_GE(t.positions.front(), iv[0] - 1e-9 * std::abs(iv[0]));
    EXPECT_LE(t.positions.back(), iv[1] + 1e-9 * std::abs(iv[1]));
    EXPECT_GE(t.positions.size(), 3u);
    EXPECT_LE(t.positions.size(), 12u);
    for (std::size_t i = 1; i < t.positions.size(); ++i) {
      EXPECT_NEAR(t.positions[i] - t.positions[i - 1], t.step, 1e-9 * t.step);
    }
    // The next tick either side falls outside the interval: none was left out.
    EXPECT_LT(t.positions.front() - t.step, iv[0]);
    EXPECT_GT(t.positions.back() + t.step, iv[1]);
  }
}

TEST(NiceTicks, KnownCase) {
  // Heckbert's example spirit: [0, 1] with ~6 ticks steps by 0.2.
  const TickSet t = NiceTicks(0.0, 1.0, 6);
  EXPECT_DOUBLE_EQ(t.step, 0.2);
  EXPECT_EQ(t.decimals, 1);
  EXPECT_EQ(t.positions.size(), 6u);
}

TEST(NiceTicks, DegenerateIntervalGivesNoTicks) {
  EXPECT_TRUE(NiceTicks(1.0, 1.0).positions.empty());
  EXPECT_TRUE(NiceTicks(2.0, 1.0).positions.empty());
  EXPECT_TRUE(NiceTicks(0.0, NAN).positions.empty());
}

TEST(NiceRange, EnclosesTheIntervalOnTicks) {
  const auto [lo, hi] = NiceRange(-3.7, 12.2, 6);
  EXPECT_LE(lo, -3.7);
  EXPECT_GE(hi, 12.2);
  const TickSet t = NiceTicks(lo, hi, 6);
  EXPECT_NEAR(t.positions.front(), lo, 1e-12);
  EXPECT_NEAR(t.positions.back(), hi, 1e-12);
}

TEST(FormatTick, NegativeZeroIsZero) {
  EXPECT_EQ(FormatTick(-0.0, 0), "0");
  EXPECT_EQ(FormatTick(-1e-12, 2), "0.00");
  EXPECT_EQ(FormatTick(-2.5, 1), "-2.5");
  EXPECT_EQ(FormatTick(1500, 0), "1500");
}

}  // namespace
}  // namespace magcal::report
