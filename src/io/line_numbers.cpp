#include "magcal/io/line_numbers.h"

#include <algorithm>
#include <stdexcept>

namespace magcal::io {

LineNumbers::LineNumbers(const std::vector<std::size_t>& lines) {
  Append(lines.begin(), lines.end());
}

void LineNumbers::push_back(std::size_t line) {
  if (runs_.empty() || runs_.back().first_line + (size_ - runs_.back().first_row) != line) {
    runs_.push_back({size_, line});
  }
  ++size_;
}

std::size_t LineNumbers::operator[](std::size_t row) const {
  if (row >= size_) throw std::logic_error("LineNumbers: row out of range");
  // The last run that starts at or before `row`.
  const auto it = std::upper_bound(runs_.begin(), runs_.end(), row,
                                   [](std::size_t r, const Run& run) { return r < run.first_row; });
  const Run& run = *(it - 1);
  return run.first_line + (row - run.first_row);
}

std::vector<std::size_t> LineNumbers::ToVector() const {
  std::vector<std::size_t> out;
  out.reserve(size_);
  for (std::size_t j = 0; j < runs_.size(); ++j) {
    const std::size_t end = j + 1 < runs_.size() ? runs_[j + 1].first_row : size_;
    for (std::size_t r = runs_[j].first_row; r < end; ++r) {
      out.push_back(runs_[j].first_line + (r - runs_[j].first_row));
    }
  }
  return out;
}

}  // namespace magcal::io
