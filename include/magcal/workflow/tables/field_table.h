#pragma once
// The geomagnetic field as a table (`magcal field`): the field elements of a model at one point,
// or at every row of a CSV of points, as CSV. Columns: year, lat_deg, lon_deg, alt_km (r_km when
// geocentric), X north, Y east, Z down, F, H (nT), D, I (deg) and their yearly rates.

#include <cstddef>
#include <string>
#include <vector>

#include "magcal/field/magnetic_model.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"

namespace magcal::workflow {

/// How to read the points. Defaults: geodetic positions, dates outside the validity evaluated
/// with a warning, no fixed date.
struct FieldTableOptions {
  /// Positions are geocentric (latitude, radius in km) and the output is in the geocentric NED
  /// frame; else geodetic WGS84 (latitude, height above the ellipsoid in km) and geodetic NED.
  bool geocentric = false;
  /// Dates outside the model's validity: kAllow evaluates them (a warning), kError refuses.
  field::DatePolicy dates = field::DatePolicy::kAllow;
  /// The date of rows whose CSV has neither a year nor a time column: ISO 8601 or a decimal year
  /// ("" requires such a column).
  std::string date;
};

/// What was written.
struct FieldTableSummary {
  std::size_t num_rows = 0;              ///< rows written
  std::size_t num_outside_validity = 0;  ///< rows whose date is outside the model's validity
  std::vector<std::string> warnings;     ///< the first date outside the validity, and the count
};

/// The header line (with its newline).
std::string FieldTableHeader(bool geocentric);

/// Writes the header and the row of one point: `decimal_year`, latitude and longitude (deg),
/// height above the ellipsoid or radius (km, as `options.geocentric` says). `context` names the
/// flags in messages. Throws InputError for an impossible position, or a date refused by
/// `options.dates`.
FieldTableSummary WriteFieldPoint(const field::MagneticModel& model, double decimal_year,
                                  double lat_deg, double lon_deg, double alt_or_radius_km,
                                  const FieldTableOptions& options, const std::string& context,
                                  io::AtomicOutputFile& out);

/// Writes the header and one row per row of `points`. Columns, by name (case-insensitive):
/// the date from `year` or `decimal_year` (a decimal year or ISO 8601), else from a time column
/// (the names io::DefaultTimeColumnNames lists), else `options.date`; `lat_deg` or `lat`;
/// `lon_deg` or `lon`; `alt_km`, `height_km`, `h_km` or `alt` (geodetic), `r_km` or `radius_km`
/// (geocentric). Throws InputError naming the file, line and column of a missing column or a bad
/// cell. The header is written even when there are no rows.
FieldTableSummary WriteFieldTable(const field::MagneticModel& model, io::CsvReader& points,
                                  const FieldTableOptions& options, io::AtomicOutputFile& out);

}  // namespace magcal::workflow
