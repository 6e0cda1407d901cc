#pragma once
// Medians for the plausibility checks of a data set, without copying a 10^7-sample column.

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <utility>
#include <vector>

#include "magcal/core/statistics.h"

namespace magcal::workflow::detail {

/// The median of `v` (the upper one of an even count); 0 for none. Takes `v` by value: it is
/// reordered.
/// The median of value(j) over at most 2^17 evenly spaced j in [0, n) (every j when n ≤ 2^17):
/// what the unit and plausibility checks use. They tell a unit off by a factor of 1000, or a
/// residual of several percent of |B|, which such a median tells as well as all samples, for a
/// 1 MB buffer instead of a copy of the column.
template <class Value>
double MedianOfSpaced(std::size_t n, const Value& value) {
  const std::size_t step = std::max<std::size_t>(1, n >> 17);
  std::vector<double> v;
  v.reserve(n / step + 1);
  for (std::size_t j = 0; j < n; j += step) v.push_back(value(j));
  return magcal::Median(std::move(v));
}

}  // namespace magcal::workflow::detail
