#pragma once
// The time base of a time column: the unit of its numbers (from the column name, e.g. time_us,
// TimeUS, time_usec, time_boot_ms, or --time-units) and the UTC of time zero (--time-offset).
// ISO 8601 cells are absolute UTC and are taken as they are.

#include <cstddef>
#include <string>
#include <string_view>

#include "magcal/io/csv_reader.h"

namespace magcal::io {

/// t = value × seconds_per_unit + offset_s for numeric cells.
struct TimeBase {
  double seconds_per_unit = 1.0;
  std::string unit = "s";   ///< canonical symbol: s, ms, us, ns
  double offset_s = 0.0;    ///< Unix seconds of time zero (0: the numbers are Unix seconds)
  bool has_offset = false;  ///< an offset was given
  bool saw_iso = false;     ///< some cell was ISO 8601 (absolute UTC)
  bool saw_number = false;  ///< some cell was a number
  /// Seconds only by default: neither the column's name nor --time-units gave the unit.
  bool unit_assumed = false;

  /// One cell of `reader`'s current row as seconds (Unix seconds if the base is UTC). Throws
  /// InputError naming the place for a cell that is neither a number nor an ISO 8601 instant.
  double Read(const CsvReader& reader, int column);
  /// A numeric cell as seconds (value × seconds_per_unit + offset_s) into `*t_s`; false for a
  /// cell that is not a number (an ISO 8601 instant, or bad: the reader's TimeSeconds says
  /// which). Records nothing (const), so threads may share one base.
  bool NumericSeconds(std::string_view cell, double* t_s) const;
};

/// The time base of column `column_name`: the unit from `units` ("" = from the name; a name
/// without a unit is seconds) and the offset from `offset` ("" = none; Unix seconds or ISO 8601).
/// Throws InputError for an unknown unit, a name that contradicts `units`, or a malformed offset.
TimeBase ResolveTimeBase(const std::string& column_name, const std::string& units,
                         const std::string& offset, const std::string& source);

// ---- Dates of `magcal field`: decimal years, Unix seconds and ISO 8601 told apart -----------

/// What a date column's name says its numbers are.
enum class DateColumnKind {
  kYears,    ///< "year", "decimal_year": numbers are decimal years
  kSeconds,  ///< "unix_s", "t_unix_s", "time_s": numbers are Unix seconds
  kEither,   ///< "date", "time", "time_utc": told apart by value, or refused
};
/// The kind of a column name.
DateColumnKind DateKindOfColumn(std::string_view name);

/// The decimal year of one cell. ISO 8601 text is read as UTC. A number is read as `kind`
/// says; for kEither, 1000 ≤ v ≤ 3000 is a decimal year (as Unix seconds it would be a few
/// minutes after 1970-01-01) and v ≥ 1e8 is Unix seconds (after 1973-03); anything else is
/// refused as ambiguous. kYears refuses v > 1e6 (Unix seconds in a year column), kSeconds
/// refuses 1000 ≤ v ≤ 3000 (a year in a seconds column). Throws InputError (at context, line,
/// column).
double DecimalYearOfCell(std::string_view text, DateColumnKind kind, const std::string& context,
                         std::size_t line = 0, const std::string& column = {});

}  // namespace magcal::io
