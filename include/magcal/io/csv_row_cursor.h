#pragma once
// The data rows of a run of whole lines of a CsvReader's input (a CsvLineBlock, or a part of
// one cut at a line end), read as CsvReader::Next reads them: comment and blank lines skipped,
// LF or CRLF, double-quoted fields, the same errors naming the file, line and column. Several
// cursors over different parts of a block can run on different threads at once: a cursor reads
// only the reader's constant parts (header, options, source, column labels).

#include <cstddef>
#include <deque>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/io/csv_reader.h"

namespace magcal::io {

/// Thread-safety: one thread per cursor; cursors over one reader share nothing mutable.
class CsvRowCursor {
 public:
  /// `text`: whole lines of `reader`'s input (the reader must outlive the cursor);
  /// `lines_before`: the physical lines of the input before them, so that line() is the file's
  /// line (0 gives lines counted from the start of `text`); `wanted`: the columns field() will
  /// be asked for (empty: all), so the others need not be split out.
  CsvRowCursor(const CsvReader& reader, std::string_view text, std::size_t lines_before,
               const std::vector<int>& wanted = {});

  /// Advances to the next data row; false at the end of `text`. Throws InputError (file and
  /// line) for a row whose number of fields differs from the header's, an unclosed quote, or a
  /// line longer than CsvOptions::max_line_bytes.
  bool Next();

  /// 1-based line of the current row (lines_before + its line in `text`).
  std::size_t line() const { return row_line_; }
  /// Physical lines read so far (lines_before + lines of `text` consumed).
  std::size_t lines() const { return lines_; }
  /// The current row's text without its line end.
  std::string_view row_text() const { return row_text_; }
  /// Field `column` of the current row (unquoted, not trimmed); only a wanted column.
  std::string_view field(int column) const { return fields_[static_cast<std::size_t>(column)]; }
  /// As CsvReader::Number: a finite decimal number, else InputError naming file, line, column.
  double Number(int column) const;
  /// As CsvReader::TimeSeconds: seconds or an ISO 8601 UTC instant.
  double TimeSeconds(int column) const;
  /// Throws InputError at the current line and the given column (-1: no column).
  [[noreturn]] void Fail(int column, const std::string& message) const;

  const std::string& source() const { return reader_->source(); }
  const std::vector<std::string>& header() const { return reader_->header(); }

 private:
  const CsvReader* reader_;
  const char* next_;
  const char* end_;
  std::size_t lines_;
  std::size_t row_line_ = 0;
  std::vector<char> wanted_;  // per header column: split out by the fast path
  std::size_t split_ = 0;     // one past the last wanted column (the rest is only counted)
  std::vector<std::string_view> fields_;
  std::deque<std::string> unescaped_;  // quoted fields with "" escapes
  std::string_view row_text_;
};

}  // namespace magcal::io
