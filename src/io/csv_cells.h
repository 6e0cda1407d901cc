#pragma once
// Internal to the CSV reader: splitting a line into fields and converting cells, without any
// reader state, so that chunks of lines can be parsed on several threads at once. Errors are
// returned as messages without a place; the caller adds file, line and column.

#include <cstddef>
#include <deque>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/text.h"

namespace magcal::io::csv_detail {

/// `s` in single quotes, cut to 40 characters, control characters shown as '?'.
std::string Quoted(std::string_view s);

/// Splits `text` (one line, no line end) at `delimiter`, honouring double-quoted fields ("" is a
/// literal quote; their unescaped text is kept in `unescaped`). Stops with an error after
/// `max_fields` fields. Returns false with `*error` set (e.g. "unterminated quoted field
/// (column 3)") for a malformed line.
bool SplitFields(std::string_view text, char delimiter, std::size_t max_fields,
                 std::vector<std::string_view>* out, std::deque<std::string>* unescaped,
                 std::string* error);

/// Number of physical lines in [p, end): its line ends, and one more for a last line without
/// one (16 bytes at a time with SSE2).
std::size_t CountLines(const char* p, const char* end);

/// One past the last field `wanted` marks (0 if none): SplitUnquotedFields only counts the
/// fields after it.
std::size_t SplitCount(const std::vector<char>& wanted);

/// The fast path of SplitFields for the common line without a double quote: finds the field
/// boundaries 16 bytes at a time (SSE2 where available) and fills `out` (resized to
/// `num_fields` = wanted.size()) only at the fields where `wanted` is true, the others left as
/// they were. Past field `split` (SplitCount(wanted)) it only counts delimiters and looks for
/// quotes. Returns false, touching nothing the caller relies on, when the line holds a quote or
/// has more than `num_fields` fields: then SplitFields gives the exact answer or error.
/// Otherwise returns true and sets `*fields` to the line's field count (which the caller
/// compares with the header's).
bool SplitUnquotedFields(std::string_view text, char delimiter, const std::vector<char>& wanted,
                         std::size_t split, std::vector<std::string_view>* out,
                         std::size_t* fields);

/// Why a cell that is not a finite number was refused ("empty cell: ...", "malformed number
/// ...", "value ... is not finite ...", "... out of the range of a double").
std::string NumberProblem(std::string_view cell);

/// A time cell: seconds, or an ISO 8601 UTC instant. False with `*error` set if it is neither.
bool ParseTimeCell(std::string_view cell, const std::string& source, double* value,
                   std::string* error);

}  // namespace magcal::io::csv_detail
