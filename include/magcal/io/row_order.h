#pragma once
// Putting the rows of a time series in order, as real telemetry needs: exact duplicate rows
// (a logger that wrote a packet twice) are dropped, rows out of time order are sorted, and two
// different rows at the same time are refused, naming both lines.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "magcal/io/line_numbers.h"

namespace magcal::io {

/// What OrderRows did.
struct RowOrder {
  /// Indices of the rows to keep, in increasing time; empty when `unchanged`.
  std::vector<std::size_t> keep;
  /// The rows were in time order with no duplicate: every row is kept as it is, and `keep` is
  /// left empty (a 10^7-row file then costs no index array).
  bool unchanged = false;
  /// Number of rows kept.
  std::size_t kept(std::size_t rows) const { return unchanged ? rows : keep.size(); }
  /// Index of the j-th row kept.
  std::size_t row(std::size_t j) const { return unchanged ? j : keep[j]; }
  std::size_t duplicates = 0;     ///< exact duplicate rows dropped
  std::size_t out_of_order = 0;   ///< rows whose time was before the previous row's
  std::vector<std::size_t> duplicate_lines;  ///< file lines of the dropped duplicates (first 20)
  bool sorted() const { return out_of_order > 0; }
  /// Warnings for the user ("" parts omitted): duplicates dropped, rows sorted.
  std::vector<std::string> Warnings(const std::string& source) const;
};

/// Orders `n` rows by `time_s` (n values). Rows at equal times are compared by `same_row(i, j)`
/// (true when rows i and j hold the same values in every column read): equal ones are exact
/// duplicates and dropped, keeping the first. Throws InputError naming `source` and the two
/// lines (`lines`, 1-based) of two different rows with the same time. `same_row` is called only
/// for rows with equal times, so a series with distinct times costs O(n) (O(n log n) unsorted).
RowOrder OrderRows(std::span<const double> time_s,
                   const std::function<bool(std::size_t, std::size_t)>& same_row,
                   const LineNumbers& lines, const std::string& source);

}  // namespace magcal::io
