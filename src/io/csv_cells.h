#pragma once
// Internal to the CSV reader: splitting a line into fields and converting cells, without any
// reader state, so that chunks of lines can be parsed on several threads at once. Errors are
// returned as messages without a place; the caller adds file, line and column.

#include <cstddef>
#include <deque>
#include <string>
#include <string_view>
#include <vector>

namespace magcal::io::csv_detail {

inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

std::string_view Trim(std::string_view s);

/// `s` in single quotes, cut to 40 characters, control characters shown as '?'.
std::string Quoted(std::string_view s);

/// Splits `text` (one line, no line end) at `delimiter`, honouring double-quoted fields ("" is a
/// literal quote; their unescaped text is kept in `unescaped`). Stops with an error after
/// `max_fields` fields. Returns false with `*error` set (e.g. "unterminated quoted field
/// (column 3)") for a malformed line.
bool SplitFields(std::string_view text, char delimiter, std::size_t max_fields,
                 std::vector<std::string_view>* out, std::deque<std::string>* unescaped,
                 std::string* error);

/// Why a cell that is not a finite number was refused ("empty cell: ...", "malformed number
/// ...", "value ... is not finite ...", "... out of the range of a double").
std::string NumberProblem(std::string_view cell);

/// A time cell: seconds, or an ISO 8601 UTC instant. False with `*error` set if it is neither.
bool ParseTimeCell(std::string_view cell, const std::string& source, double* value,
                   std::string* error);

}  // namespace magcal::io::csv_detail
