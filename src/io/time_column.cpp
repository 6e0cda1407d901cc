#include "magcal/io/time_column.h"

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/units.h"

namespace magcal::io {

bool TimeBase::NumericSeconds(std::string_view cell, double* t_s) const {
  double v = 0.0;
  if (!ParseFiniteDouble(cell, &v)) return false;
  *t_s = v * seconds_per_unit + offset_s;
  return true;
}

double TimeBase::Read(const CsvReader& reader, int column) {
  double t = 0.0;
  if (NumericSeconds(reader.field(column), &t)) {
    saw_number = true;
    return t;
  }
  t = reader.TimeSeconds(column);  // ISO 8601 UTC, or a message naming the cell
  saw_iso = true;
  return t;
}

TimeBase ResolveTimeBase(const std::string& column_name, const std::string& units,
                         const std::string& offset, const std::string& source) {
  TimeBase b;
  const ColumnUnit cu = SplitColumnUnit(column_name);
  std::optional<UnitInfo> from_name;
  if (cu.unit && cu.unit->quantity == Quantity::kTime) from_name = cu.unit;
  UnitInfo unit{"s", Quantity::kTime, 1.0};
  if (!units.empty()) {
    unit = ParseUnit(units, Quantity::kTime, "--time-units");
    if (from_name && from_name->symbol != unit.symbol) {
      throw InputError("contradictory time units: the column name '" + column_name + "' says " +
                           std::string(from_name->symbol) + " but --time-units " + units +
                           " was given; drop --time-units or rename the column",
                       source);
    }
  } else if (from_name) {
    unit = *from_name;
  }
  b.unit = std::string(unit.symbol);
  b.seconds_per_unit = unit.to_base;
  b.unit_assumed = units.empty() && !from_name;
  if (!offset.empty()) {
    b.has_offset = true;
    b.offset_s = ParseTimeSeconds(offset, "--time-offset");
  }
  return b;
}

DateColumnKind DateKindOfColumn(std::string_view name) {
  const std::string n = NormalizeName(name);
  if (n == "year" || n == "decimal_year" || n == "years" || n == "epoch_year") {
    return DateColumnKind::kYears;
  }
  if (n == "unix_s" || n == "t_unix_s" || n == "time_s" || n == "unix_time") {
    return DateColumnKind::kSeconds;
  }
  return DateColumnKind::kEither;
}

double DecimalYearOfCell(std::string_view text, DateColumnKind kind, const std::string& context,
                         std::size_t line, const std::string& column) {
  double v = 0.0;
  if (!ParseFiniteDouble(text, &v)) {
    try {
      return DecimalYearFromUnix(ParseIso8601Utc(text, context));
    } catch (const InputError&) {
      throw InputError("'" + std::string(text) +
                           "' is neither a number (decimal year or Unix seconds) nor an ISO 8601 "
                           "date such as 2010-12-01T06:00Z",
                       context, line, column);
    }
  }
  const bool year_like = v >= 1000.0 && v <= 3000.0;
  switch (kind) {
    case DateColumnKind::kYears:
      if (v > 1e6) {
        throw InputError("'" + std::string(text) +
                             "' in a year column looks like Unix seconds; name the column unix_s",
                         context, line, column);
      }
      return v;
    case DateColumnKind::kSeconds:
      if (year_like) {
        throw InputError("'" + std::string(text) +
                             "' in a seconds column looks like a decimal year; name the column "
                             "year",
                         context, line, column);
      }
      return DecimalYearFromUnix(v);
    case DateColumnKind::kEither:
      if (year_like) return v;
      if (v >= 1e8) return DecimalYearFromUnix(v);
      throw InputError("'" + std::string(text) +
                           "' is ambiguous: neither a decimal year (1000..3000) nor Unix seconds "
                           "after 1973; name the column year (decimal years) or unix_s (seconds), "
                           "or write ISO 8601 dates",
                       context, line, column);
  }
  return v;
}

}  // namespace magcal::io
