#include "magcal/io/csv_row_cursor.h"

#include <cstring>
#include <stdexcept>

#include "csv_cells.h"
#include "magcal/core/error.h"

namespace magcal::io {

CsvRowCursor::CsvRowCursor(const CsvReader& reader, std::string_view text, std::size_t lines_before,
                           const std::vector<int>& wanted)
    : reader_(&reader),
      next_(text.data()),
      end_(text.data() + text.size()),
      lines_(lines_before),
      wanted_(reader.num_columns(), wanted.empty() ? 1 : 0) {
  for (int c : wanted) {
    if (c < 0 || static_cast<std::size_t>(c) >= wanted_.size()) {
      throw std::logic_error("CsvRowCursor: wanted column index out of range");
    }
    wanted_[static_cast<std::size_t>(c)] = 1;
  }
  split_ = csv_detail::SplitCount(wanted_);
}

bool CsvRowCursor::Next() {
  const CsvOptions& o = reader_->options();
  while (next_ < end_) {
    const void* nl = std::memchr(next_, '\n', static_cast<std::size_t>(end_ - next_));
    const char* stop = nl ? static_cast<const char*>(nl) : end_;
    std::string_view text(next_, static_cast<std::size_t>(stop - next_));
    next_ = nl ? stop + 1 : end_;
    ++lines_;
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    if (text.size() > o.max_line_bytes) {
      throw InputError("line longer than " + std::to_string(o.max_line_bytes) +
                           " bytes (the limit, CsvOptions::max_line_bytes): not a CSV file of "
                           "rows, or one without line ends",
                       source(), lines_);
    }
    std::size_t i = 0;
    while (i < text.size() && magcal::IsBlank(text[i])) ++i;
    if (i == text.size() || text[i] == o.comment) continue;
    row_line_ = lines_;
    row_text_ = text;
    std::size_t num_fields = 0;
    if (!csv_detail::SplitUnquotedFields(text, o.delimiter, wanted_, split_, &fields_,
                                         &num_fields)) {
      std::string error;
      if (!csv_detail::SplitFields(text, o.delimiter, o.max_columns, &fields_, &unescaped_,
                                   &error)) {
        throw InputError(error, source(), row_line_);
      }
      num_fields = fields_.size();
    }
    if (num_fields != wanted_.size()) {
      throw InputError("row has " + std::to_string(num_fields) + " fields, the header has " +
                           std::to_string(wanted_.size()) + " (unequal row length)",
                       source(), row_line_);
    }
    return true;
  }
  row_text_ = {};
  return false;
}

void CsvRowCursor::Fail(int column, const std::string& message) const {
  throw InputError(message, source(), row_line_, reader_->ColumnLabel(column));
}

double CsvRowCursor::Number(int column) const {
  const std::string_view cell = field(column);
  double v = 0.0;
  if (ParseFiniteDouble(cell, &v)) return v;
  Fail(column, csv_detail::NumberProblem(cell));
}

double CsvRowCursor::TimeSeconds(int column) const {
  double v = 0.0;
  std::string error;
  if (csv_detail::ParseTimeCell(field(column), source(), &v, &error)) return v;
  Fail(column, error);
}

}  // namespace magcal::io
