#pragma once
// Putting the rows of a time series in order, as real telemetry needs: exact duplicate rows
// (a logger that wrote a packet twice) are dropped, rows out of time order are sorted, and two
// different rows at the same time are refused, naming both lines.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace magcal::io {

/// What OrderRows did.
struct RowOrder {
  std::vector<std::size_t> keep;  ///< indices of the rows to keep, in increasing time
  std::size_t duplicates = 0;     ///< exact duplicate rows dropped
  std::size_t out_of_order = 0;   ///< rows whose time was before the previous row's
  std::vector<std::size_t> duplicate_lines;  ///< file lines of the dropped duplicates (first 20)
  bool sorted() const { return out_of_order > 0; }
  /// Warnings for the user ("" parts omitted): duplicates dropped, rows sorted.
  std::vector<std::string> Warnings(const std::string& source) const;
};

/// Orders rows by `time_s`; rows are duplicates when their times are equal and `row_hash`
/// (a hash of the row's text) is equal. Throws InputError naming `source` and the two lines
/// (`lines`, 1-based) of two different rows with the same time.
RowOrder OrderRows(const std::vector<double>& time_s, const std::vector<std::uint64_t>& row_hash,
                   const std::vector<std::size_t>& lines, const std::string& source);

/// A 64-bit FNV-1a hash of a row's text (blanks at the ends ignored).
std::uint64_t RowHash(std::string_view text);

}  // namespace magcal::io
