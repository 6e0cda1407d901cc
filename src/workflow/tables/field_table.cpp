#include "magcal/workflow/tables/field_table.h"

#include <cstdio>
#include <initializer_list>
#include <optional>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/columns.h"
#include "magcal/io/time_column.h"

namespace magcal::workflow {
namespace {

// Appends one point's row to `out`, counting and warning about a date outside the validity.
void WriteRow(const field::MagneticModel& model, double year, double lat_deg, double lon_deg,
              double alt_or_r_km, const FieldTableOptions& options, const std::string& context,
              io::AtomicOutputFile& out, FieldTableSummary* summary) {
  const std::string warning = model.DateWarning(year, options.dates, context);
  if (!warning.empty() && summary->num_outside_validity++ == 0) {
    summary->warnings.push_back(context + ": " + warning);
  }
  field::FieldElements e;
  try {
    e = options.geocentric
            ? model.EvaluateGeocentric(year,
                                       {alt_or_r_km, lat_deg * kRadPerDeg, lon_deg * kRadPerDeg})
            : model.Evaluate(year, {lat_deg * kRadPerDeg, lon_deg * kRadPerDeg, alt_or_r_km});
  } catch (const InputError& err) {
    throw InputError(err.message(), context, err.line(), err.column());
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%.6f,%.8g,%.8g,%.6g,%.3f,%.3f,%.3f,%.3f,%.3f,%.5f,%.5f,%.3f,%.3f,%.3f,%.3f,"
                "%.3f,%.5f,%.5f\n",
                year, lat_deg, lon_deg, alt_or_r_km, e.x_nT, e.y_nT, e.z_nT, e.f_nT, e.h_nT,
                e.declination_rad / kRadPerDeg, e.inclination_rad / kRadPerDeg, e.xdot_nT_per_yr,
                e.ydot_nT_per_yr, e.zdot_nT_per_yr, e.fdot_nT_per_yr, e.hdot_nT_per_yr,
                e.declination_dot_rad_per_yr / kRadPerDeg,
                e.inclination_dot_rad_per_yr / kRadPerDeg);
  out.Write(buf);
  ++summary->num_rows;
}

// Index of the first of `names` in the header (case-insensitive), or -1.
int FindAny(const io::CsvReader& csv, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const int c = csv.FindColumn(n);
    if (c >= 0) return c;
  }
  return -1;
}

void CountOutside(FieldTableSummary* s) {
  if (s->num_outside_validity > 1) {
    s->warnings.push_back(std::to_string(s->num_outside_validity) +
                          " rows are outside the model's validity");
  }
}

}  // namespace

std::string FieldTableHeader(bool geocentric) {
  return std::string("year,lat_deg,lon_deg,") + (geocentric ? "r_km" : "alt_km") +
         ",x_nT,y_nT,z_nT,f_nT,h_nT,d_deg,i_deg,xdot_nT_per_yr,ydot_nT_per_yr,"
         "zdot_nT_per_yr,fdot_nT_per_yr,hdot_nT_per_yr,ddot_deg_per_yr,idot_deg_per_yr\n";
}

FieldTableSummary WriteFieldPoint(const field::MagneticModel& model, double decimal_year,
                                  double lat_deg, double lon_deg, double alt_or_radius_km,
                                  const FieldTableOptions& options, const std::string& context,
                                  io::AtomicOutputFile& out) {
  FieldTableSummary s;
  out.Write(FieldTableHeader(options.geocentric));
  WriteRow(model, decimal_year, lat_deg, lon_deg, alt_or_radius_km, options, context, out, &s);
  CountOutside(&s);
  return s;
}

FieldTableSummary WriteFieldTable(const field::MagneticModel& model, io::CsvReader& csv,
                                  const FieldTableOptions& options, io::AtomicOutputFile& out) {
  const int c_year = FindAny(csv, {"year", "decimal_year"});
  const int c_time = io::FindTimeColumn(csv.header(), "", csv.source());
  const int c_lat = FindAny(csv, {"lat_deg", "lat"});
  const int c_lon = FindAny(csv, {"lon_deg", "lon"});
  const int c_h = options.geocentric ? FindAny(csv, {"r_km", "radius_km"})
                                     : FindAny(csv, {"alt_km", "height_km", "h_km", "alt"});
  auto missing = [&](const char* what) {
    throw InputError(std::string("no ") + what + " column in the header", csv.source(), csv.line());
  };
  if (c_lat < 0) missing("lat_deg");
  if (c_lon < 0) missing("lon_deg");
  if (c_h < 0) missing(options.geocentric ? "r_km" : "alt_km");
  std::optional<double> fixed_year;
  if (c_year < 0 && c_time < 0) {
    if (options.date.empty()) missing("year or time (or give --date)");
    fixed_year = ParseDecimalYear(options.date, "--date");
  }
  FieldTableSummary s;
  out.Write(FieldTableHeader(options.geocentric));
  while (csv.Next()) {
    double year;
    if (fixed_year) {
      year = *fixed_year;
    } else {
      // Decimal years, Unix seconds and ISO 8601 told apart by the column's name and the value,
      // or refused as ambiguous (io/time_column.h): a "date" of 1900.0 is a year, not 1970.
      const int col = c_year >= 0 ? c_year : c_time;
      const io::DateColumnKind kind =
          c_year >= 0 ? io::DateColumnKind::kYears
                      : io::DateKindOfColumn(csv.header()[static_cast<std::size_t>(col)]);
      year = io::DecimalYearOfCell(csv.field(col), kind, csv.source(), csv.line(),
                                   csv.ColumnLabel(col));
    }
    const double lat = csv.Number(c_lat);
    const double lon = csv.Number(c_lon);
    const double h = csv.Number(c_h);
    try {
      WriteRow(model, year, lat, lon, h, options, csv.source() + ":" + std::to_string(csv.line()),
               out, &s);
    } catch (const InputError& e) {
      throw InputError(e.message(), csv.source(), csv.line(), e.column());
    }
  }
  CountOutside(&s);
  return s;
}

}  // namespace magcal::workflow
