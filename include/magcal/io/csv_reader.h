#pragma once
// A streaming CSV reader for the files users have: a header row, columns chosen by name,
// `#` comment lines and blank lines skipped, LF or CRLF line ends, optional double-quoted fields
// ("" inside quotes is a literal quote; a quoted field may not span lines). One row at a time in
// a fixed-size buffer, so a file of any length is read in constant memory.
//
// Every error is an InputError naming the file, the 1-based line, and the column by name and
// number, with what was expected.

#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace magcal::io {

/// Options of a CsvReader. Plain struct with documented defaults.
struct CsvOptions {
  char delimiter = ',';  ///< field separator
  char comment = '#';    ///< a line whose first non-blank character is this is skipped
  std::size_t buffer_bytes = 1 << 20;  ///< read-buffer size; grows if one line is longer

  bool IsValid(std::string* why = nullptr) const;
};

/// Thread-safety: a reader is a cursor over one input (Next() mutates it): one thread at a time
/// per object; distinct readers share nothing.
class CsvReader {
 public:
  /// Opens `path` ("-" is stdin) and reads its header row. Throws InputError if the file cannot
  /// be opened, is empty, or has no header row.
  explicit CsvReader(const std::string& path, const CsvOptions& options = {});
  /// Reads from an open stream it does not own (e.g. stdin); `source` names it in messages.
  CsvReader(std::FILE* stream, std::string source, const CsvOptions& options = {});
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  /// The file name as given ("<stdin>" for "-").
  const std::string& source() const { return source_; }
  /// Column names as written in the header (trimmed, quotes removed).
  const std::vector<std::string>& header() const { return header_; }
  std::size_t num_columns() const { return header_.size(); }
  /// The header row's text as it was in the file (without the line end).
  const std::string& header_line_text() const { return header_text_; }

  /// Index of the column whose name equals `name` ignoring case and surrounding blanks; -1 if
  /// there is none.
  int FindColumn(std::string_view name) const;
  /// As FindColumn, but throws InputError "missing column NAME; the header has: ..." if absent.
  /// `purpose` (e.g. "the field x axis") is added to the message.
  int RequireColumn(std::string_view name, std::string_view purpose = {}) const;

  /// Advances to the next data row. False at the end of the input. Throws InputError if the row
  /// has a different number of fields than the header or a quote is not closed.
  bool Next();

  /// 1-based line number of the current row (or of the header before the first Next()).
  std::size_t line() const { return line_; }
  /// Number of data rows read so far.
  std::size_t rows_read() const { return rows_; }
  /// The current row's text without its line end.
  std::string_view row_text() const { return row_text_; }
  /// Field `column` of the current row (unquoted, not trimmed).
  std::string_view field(int column) const { return fields_[static_cast<std::size_t>(column)]; }

  /// Field `column` parsed as a finite decimal number (std::from_chars; blanks around it allowed).
  /// Throws InputError naming the file, line and column for an empty cell, a malformed number,
  /// or NaN/inf.
  double Number(int column) const;
  /// Field `column` parsed as a time: a number of seconds, or an ISO 8601 UTC instant
  /// (magcal::ParseTimeSeconds). Throws InputError naming the place.
  double TimeSeconds(int column) const;

  /// "NAME (column N)" for messages.
  std::string ColumnLabel(int column) const;
  /// Throws InputError at the current line and the given column (-1: no column).
  [[noreturn]] void Fail(int column, const std::string& message) const;

 private:
  void Init();
  bool ReadLine(std::string_view* line);  // next physical line, without line end; false at EOF
  void Split(std::string_view line, std::vector<std::string_view>* out);

  CsvOptions options_;
  std::string source_;
  std::FILE* file_ = nullptr;
  bool owns_file_ = false;
  bool eof_ = false;
  std::vector<char> buffer_;
  std::size_t begin_ = 0;  // first unread byte in buffer_
  std::size_t end_ = 0;    // one past the last valid byte
  std::size_t physical_line_ = 0;
  std::size_t line_ = 0;
  std::size_t rows_ = 0;
  std::string header_text_;
  std::vector<std::string> header_;
  std::vector<std::string_view> fields_;
  std::vector<std::string> unescaped_;  // storage for quoted fields with "" escapes
  std::string_view row_text_;
};

/// Parses a whole cell as a finite double; false if it is not one (no exception). Accepts
/// blanks around it and a leading '+'.
bool ParseFiniteDouble(std::string_view text, double* value);

/// Lower-cased copy of `s` with surrounding blanks removed.
std::string NormalizeName(std::string_view s);

}  // namespace magcal::io
