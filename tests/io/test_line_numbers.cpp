// LineNumbers (runs of consecutive file lines) against a plain vector of one line per row.
#include <gtest/gtest.h>

#include <cstddef>
#include <random>
#include <stdexcept>
#include <vector>

#include "magcal/io/line_numbers.h"

namespace magcal::io {
namespace {

// Rows of a data file: mostly consecutive lines, with gaps (comments, blank lines, skipped rows)
// of random length; every row's line, the selection of rows in any order and the number of runs
// agree with the plain vector.
TEST(LineNumbers, RandomFileLinesReadBackAsTheVectorOfThem) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<std::size_t> want;
    std::size_t line = 1 + rng() % 5, gaps = 0;
    const std::size_t n = rng() % 2000;
    for (std::size_t i = 0; i < n; ++i) {
      if (i > 0 && rng() % 50 == 0) {
        line += 1 + rng() % 4;
        ++gaps;
      }
      want.push_back(line++);
    }
    LineNumbers got;
    for (std::size_t i = 0; i < n; i += 7) {
      got.Append(want.begin() + static_cast<std::ptrdiff_t>(i),
                 want.begin() + static_cast<std::ptrdiff_t>(std::min(n, i + 7)));
    }
    ASSERT_EQ(got.size(), n);
    EXPECT_EQ(got.runs(), n == 0 ? 0 : gaps + 1);
    EXPECT_EQ(got.ToVector(), want);
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(got[i], want[i]) << trial << " row " << i;
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < n; ++i) rows.push_back(rng() % n);
    std::vector<std::size_t> picked;
    for (std::size_t r : rows) picked.push_back(want[r]);
    EXPECT_EQ(got.Select(rows).ToVector(), picked);
    EXPECT_EQ(LineNumbers(want).ToVector(), want);
  }
}

TEST(LineNumbers, AFileOfConsecutiveRowsIsOneRunAndARowPastTheEndIsABug) {
  LineNumbers l;
  for (std::size_t i = 0; i < 100000; ++i) l.push_back(2 + i);
  EXPECT_EQ(l.runs(), 1u);
  EXPECT_EQ(l[99999], 100001u);
  EXPECT_THROW(l[100000], std::logic_error);
  // Lines going backwards (rows sorted by time) start a new run each.
  LineNumbers back(std::vector<std::size_t>{9, 8, 7});
  EXPECT_EQ(back.runs(), 3u);
  EXPECT_EQ(back.ToVector(), (std::vector<std::size_t>{9, 8, 7}));
}

}  // namespace
}  // namespace magcal::io
