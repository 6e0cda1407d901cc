#pragma once
// The file line of each row of a table, stored as runs of consecutive lines.

#include <cstddef>
#include <vector>

namespace magcal::io {

/// The 1-based file line of each of size() rows, for messages that name a row's line.
///
/// Why runs and not a line per row: the rows of a data file follow one another, except where a
/// comment, a blank line or a skipped row comes between them, so the lines are a few runs of
/// consecutive numbers. A 10^7-row file then costs a few bytes instead of 80 MB. A table whose
/// rows were reordered costs at most one run (16 bytes) per row.
///
/// Invariant: runs_ is ordered by first_row, runs_[0].first_row == 0 when non-empty, and run j
/// covers rows [runs_[j].first_row, runs_[j + 1].first_row) (the last one up to size()), row r of
/// it at line runs_[j].first_line + (r - runs_[j].first_row).
class LineNumbers {
 public:
  LineNumbers() = default;
  /// From one line per row (tests, and tables built row by row).
  explicit LineNumbers(const std::vector<std::size_t>& lines);

  /// Appends a row at file line `line`.
  void push_back(std::size_t line);
  /// Appends rows at the lines [first, last).
  template <class It>
  void Append(It first, It last) {
    for (; first != last; ++first) push_back(*first);
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  /// Line of row `row` (< size()): O(log runs).
  std::size_t operator[](std::size_t row) const;
  /// The rows `rows` (each < size()) in that order.
  template <class Index>
  LineNumbers Select(const std::vector<Index>& rows) const {
    LineNumbers out;
    for (const Index r : rows) out.push_back((*this)[static_cast<std::size_t>(r)]);
    return out;
  }
  /// One line per row.
  std::vector<std::size_t> ToVector() const;
  /// Number of runs (the memory used is 16 bytes a run).
  std::size_t runs() const { return runs_.size(); }

 private:
  struct Run {
    std::size_t first_row;
    std::size_t first_line;
  };
  std::vector<Run> runs_;
  std::size_t size_ = 0;
};

}  // namespace magcal::io
