#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "magcal/core/sphere_grid.h"

namespace magcal {
namespace {

// Equal area: directions uniform on the sphere (normalised Gaussian vectors) fill every cell
// alike. With 72 cells and 144,000 samples each count is Binomial(n, 1/72), sd ~ 44; the
// chi-square statistic over 71 degrees of freedom stays below 130 (p < 1e-5) for a right grid,
// while bands equal in latitude instead of sin(latitude) give a chi-square in the thousands.
TEST(SphereGrid, UniformDirectionsFillEveryCellEqually) {
  constexpr int kLon = 12, kLat = 6, kCells = kLon * kLat;
  constexpr int kSamples = 144000;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  std::vector<int> count(kCells, 0);
  for (int i = 0; i < kSamples; ++i) {
    const int c = EqualAreaCell(Eigen::Vector3d(g(rng), g(rng), g(rng)) * 1e4, kLon, kLat);
    ASSERT_GE(c, 0);
    ASSERT_LT(c, kCells);
    ++count[static_cast<std::size_t>(c)];
  }
  const double expected = static_cast<double>(kSamples) / kCells;
  double chi2 = 0;
  for (int n : count) chi2 += (n - expected) * (n - expected) / expected;
  EXPECT_LT(chi2, 130.0);
}

TEST(SphereGrid, CellLayoutEdgesAndDegenerateVectors) {
  // Row-major from the south-west: band * num_lon + sector.
  EXPECT_EQ(EqualAreaCell({0, 0, -1}, 12, 6) / 12, 0);        // south pole: first band
  EXPECT_EQ(EqualAreaCell({0, 0, 1}, 12, 6) / 12, 5);         // north pole: last band (clamped)
  EXPECT_EQ(EqualAreaCell({-1, -1e-12, 0}, 12, 6) % 12, 0);   // just past −180°
  EXPECT_EQ(EqualAreaCell({-1, 0, 0}, 12, 6) % 12, 11);       // +180°: last sector (clamped)
  EXPECT_EQ(EqualAreaCell({1, 0.01, 0}, 12, 6), 3 * 12 + 6);  // lon ~0, just north of equator
  EXPECT_EQ(EqualAreaCell({0, 0, 0}, 12, 6), -1);
  EXPECT_EQ(EqualAreaCell({std::numeric_limits<double>::quiet_NaN(), 0, 1}, 12, 6), -1);
  EXPECT_EQ(EqualAreaCell({1, 2, 3}, 1, 1), 0);
}

}  // namespace
}  // namespace magcal
