#include "magcal/io/row_order.h"

#include <algorithm>
#include <numeric>

#include "magcal/core/error.h"

namespace magcal::io {

std::vector<std::string> RowOrder::Warnings(const std::string& source) const {
  std::vector<std::string> w;
  if (duplicates > 0) {
    std::string lines;
    for (std::size_t l : duplicate_lines) lines += (lines.empty() ? "" : ", ") + std::to_string(l);
    if (duplicates > duplicate_lines.size()) lines += ", ...";
    w.push_back(source + ": dropped " + std::to_string(duplicates) +
                " exact duplicate row" + (duplicates == 1 ? "" : "s") + " (lines " + lines + ")");
  }
  if (out_of_order > 0) {
    w.push_back(source + ": " + std::to_string(out_of_order) + " row" +
                (out_of_order == 1 ? " was" : "s were") +
                " out of time order; the rows were sorted by time");
  }
  return w;
}

RowOrder OrderRows(std::span<const double> t,
                   const std::function<bool(std::size_t, std::size_t)>& same_row,
                   const LineNumbers& lines, const std::string& source) {
  RowOrder r;
  const std::size_t n = t.size();
  bool ties = false;
  for (std::size_t i = 1; i < n; ++i) {
    r.out_of_order += t[i] < t[i - 1] ? 1 : 0;
    ties = ties || t[i] == t[i - 1];
  }
  if (r.out_of_order == 0 && !ties) {
    r.unchanged = true;
    return r;
  }
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  if (r.out_of_order > 0) {
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
  }
  r.keep.reserve(n);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = idx[j];
    if (!r.keep.empty() && t[r.keep.back()] == t[i]) {
      // Same time as a kept row: a duplicate if equal to any kept row at this time.
      bool dup = false;
      for (std::size_t m = r.keep.size(); m-- > 0 && t[r.keep[m]] == t[i];) {
        if (same_row(r.keep[m], i)) dup = true;
      }
      if (!dup) {
        throw InputError("two different rows have the same time " + std::to_string(t[i]) +
                             " s (lines " + std::to_string(lines[r.keep.back()]) + " and " +
                             std::to_string(lines[i]) +
                             "): one of them is wrong; remove one, or fix the time column",
                         source, lines[i]);
      }
      ++r.duplicates;
      if (r.duplicate_lines.size() < 20) r.duplicate_lines.push_back(lines[i]);
      continue;
    }
    r.keep.push_back(i);
  }
  return r;
}

}  // namespace magcal::io
