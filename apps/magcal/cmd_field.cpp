// magcal field: the geomagnetic field (IGRF-14, WMM2025, or a coefficient file) at one point
// given by flags, or at every row of a CSV (a Unix filter, like GeographicLib's MagneticField).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/time_column.h"

namespace magcal::cli {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct FieldFlags {
  std::string model = "igrf";
  std::string date;
  std::optional<double> lat_deg, lon_deg, alt_km, radius_km;
  bool geocentric = false;
  bool strict = false;
  std::string input = "-";
  std::string output = "-";
};

// A date flag or cell: ISO 8601 ("2010-12-01", "2010-12-01T06:00Z") or a decimal year ("2010.5").
double ParseYear(const std::string& text, const std::string& context, std::size_t line = 0,
                 const std::string& column = {}) {
  double year = 0.0;
  std::size_t used = 0;
  try {
    year = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == text.size() && used > 0) {
    if (!std::isfinite(year)) throw InputError("the year is not finite", context, line, column);
    return year;
  }
  try {
    return DecimalYearFromUnix(ParseIso8601Utc(text, context));
  } catch (const InputError&) {
    throw InputError("'" + text + "' is neither a decimal year nor an ISO 8601 date", context, line,
                     column);
  }
}

class Evaluator {
 public:
  Evaluator(const field::MagneticModel& model, const FieldFlags& f, io::AtomicOutputFile& out)
      : model_(model), f_(f), out_(out) {}

  // Prints the header once (before the first row, or at the end if there is none).
  void Header() {
    if (header_done_) return;
    header_done_ = true;
    out_.Write(std::string("year,lat_deg,lon_deg,") + (f_.geocentric ? "r_km" : "alt_km") +
               ",x_nT,y_nT,z_nT,f_nT,h_nT,d_deg,i_deg,xdot_nT_per_yr,ydot_nT_per_yr,"
               "zdot_nT_per_yr,fdot_nT_per_yr,hdot_nT_per_yr,ddot_deg_per_yr,idot_deg_per_yr\n");
  }

  // One output row; `context` names the flag or file/line for messages.
  void Row(double year, double lat_deg, double lon_deg, double alt_or_r_km,
           const std::string& context) {
    if (!model_.IsValidAt(year)) {
      model_.CheckDate(year, f_.strict ? field::DatePolicy::kError : field::DatePolicy::kAllow,
                       context);
      if (num_outside_++ == 0) {
        std::cerr << "magcal: warning: " << context << ": date " << year << " is outside "
                  << model_.name() << "'s validity (" << model_.valid_from_year() << " to "
                  << model_.valid_to_year() << "); the model is extrapolated (--strict refuses)\n";
      }
    }
    field::FieldElements e;
    try {
      e = f_.geocentric
              ? model_.EvaluateGeocentric(year, {alt_or_r_km, lat_deg * kDeg, lon_deg * kDeg})
              : model_.Evaluate(year, {lat_deg * kDeg, lon_deg * kDeg, alt_or_r_km});
    } catch (const InputError& err) {
      throw InputError(err.message(), context, err.line(), err.column());
    }
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%.6f,%.8g,%.8g,%.6g,%.3f,%.3f,%.3f,%.3f,%.3f,%.5f,%.5f,%.3f,%.3f,%.3f,%.3f,"
                  "%.3f,%.5f,%.5f\n",
                  year, lat_deg, lon_deg, alt_or_r_km, e.x_nT, e.y_nT, e.z_nT, e.f_nT, e.h_nT,
                  e.declination_rad / kDeg, e.inclination_rad / kDeg, e.xdot_nT_per_yr,
                  e.ydot_nT_per_yr, e.zdot_nT_per_yr, e.fdot_nT_per_yr, e.hdot_nT_per_yr,
                  e.declination_dot_rad_per_yr / kDeg, e.inclination_dot_rad_per_yr / kDeg);
    Header();
    out_.Write(buf);
  }

  long num_outside() const { return num_outside_; }

 private:
  const field::MagneticModel& model_;
  const FieldFlags& f_;
  io::AtomicOutputFile& out_;
  long num_outside_ = 0;
  bool header_done_ = false;
};

// Index of the first of `names` in the header (case-insensitive), or -1.
int FindAny(const io::CsvReader& csv, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    const int c = csv.FindColumn(n);
    if (c >= 0) return c;
  }
  return -1;
}

void RunCsv(io::CsvReader& csv, const FieldFlags& f, Evaluator& ev) {
  const int c_year = FindAny(csv, {"year", "decimal_year"});
  const int c_time = FindAny(csv, {"time", "date", "time_utc", "t_unix_s", "unix_s"});
  const int c_lat = FindAny(csv, {"lat_deg", "lat"});
  const int c_lon = FindAny(csv, {"lon_deg", "lon"});
  const int c_h = f.geocentric ? FindAny(csv, {"r_km", "radius_km"})
                               : FindAny(csv, {"alt_km", "height_km", "h_km", "alt"});
  auto missing = [&](const char* what) {
    throw InputError(std::string("no ") + what + " column in the header", csv.source(), csv.line());
  };
  if (c_lat < 0) missing("lat_deg");
  if (c_lon < 0) missing("lon_deg");
  if (c_h < 0) missing(f.geocentric ? "r_km" : "alt_km");
  std::optional<double> fixed_year;
  if (c_year < 0 && c_time < 0) {
    if (f.date.empty()) missing("year or time (or give --date)");
    fixed_year = ParseYear(f.date, "--date");
  }
  while (csv.Next()) {
    double year;
    if (fixed_year) {
      year = *fixed_year;
    } else {
      // Decimal years, Unix seconds and ISO 8601 told apart by the column's name and the value,
      // or refused as ambiguous (io/time_column.h).
      const int col = c_year >= 0 ? c_year : c_time;
      const io::DateColumnKind kind =
          c_year >= 0 ? io::DateColumnKind::kYears : io::DateKindOfColumn(csv.header()[static_cast<std::size_t>(col)]);
      year = io::DecimalYearOfCell(csv.field(col), kind, csv.source(), csv.line(),
                                   csv.ColumnLabel(col));
    }
    const double lat = csv.Number(c_lat);
    const double lon = csv.Number(c_lon);
    const double h = csv.Number(c_h);
    try {
      ev.Row(year, lat, lon, h, csv.source() + ":" + std::to_string(csv.line()));
    } catch (const InputError& e) {
      throw InputError(e.message(), csv.source(), csv.line(), e.column());
    }
  }
}

int Run(const FieldFlags& f) {
  const field::MagneticModel model = field::MagneticModel::BuiltinOrFile(f.model);
  // Written to a temporary and renamed at the end: a failure leaves no half-written file.
  io::AtomicOutputFile out(f.output);
  Evaluator ev(model, f, out);
  const bool point = f.lat_deg || f.lon_deg || f.alt_km || f.radius_km;
  if (point) {
    if (!f.lat_deg || !f.lon_deg) throw CLI::ValidationError("--lat/--lon", "give both");
    if (f.date.empty()) throw CLI::ValidationError("--date", "a date is required for one point");
    if (f.geocentric && !f.radius_km) {
      throw CLI::ValidationError("--radius-km", "--geocentric needs the radius from the centre");
    }
    if (!f.geocentric && f.radius_km) {
      throw CLI::ValidationError("--radius-km", "only with --geocentric (else --alt-km)");
    }
    const double year = ParseYear(f.date, "--date");
    ev.Row(year, *f.lat_deg, *f.lon_deg, f.geocentric ? *f.radius_km : f.alt_km.value_or(0.0),
           "--date/--lat/--lon");
  } else {
    io::CsvReader csv(f.input);  // "-" is stdin
    RunCsv(csv, f, ev);
  }
  ev.Header();  // a CSV without rows still gets its header
  out.Commit();
  if (ev.num_outside() > 1) {
    std::cerr << "magcal: warning: " << ev.num_outside()
              << " rows are outside the model's validity\n";
  }
  return kExitOk;
}

}  // namespace

void AddFieldCommand(CLI::App& app) {
  auto f = std::make_shared<FieldFlags>();
  CLI::App* cmd = app.add_subcommand(
      "field",
      "Geomagnetic field (IGRF-14, WMM2025 or a coefficient file) at one point from flags, or at "
      "each row of a CSV (columns year|time, lat_deg, lon_deg, alt_km; stdin to stdout). Output "
      "CSV: X north, Y east, Z down, F, H (nT), D, I (deg) and their yearly rates");
  cmd->add_option("--model", f->model,
                  "igrf (IGRF-14), wmm (WMM2025), or an IGRF text / SHC / WMM .COF file "
                  "(default igrf)");
  cmd->add_option("--date", f->date,
                  "ISO 8601 date (2010-12-01, 2010-12-01T06:00Z) or decimal year (2010.92)");
  cmd->add_option("--lat", f->lat_deg, "latitude (deg; geodetic unless --geocentric)");
  cmd->add_option("--lon", f->lon_deg, "longitude (deg, east positive)");
  cmd->add_option("--alt-km", f->alt_km, "height above the WGS84 ellipsoid (km, default 0)");
  cmd->add_option("--radius-km", f->radius_km, "with --geocentric: distance from the centre (km)");
  cmd->add_flag("--geocentric", f->geocentric,
                "positions are geocentric (latitude, radius); output in the geocentric NED frame");
  cmd->add_flag("--strict", f->strict,
                "refuse dates outside the model's validity (default: warn and extrapolate)");
  cmd->add_option("input", f->input, "CSV of points (default '-': stdin) when no --lat/--lon");
  cmd->add_option("-o,--output", f->output, "output CSV (default: stdout)");
  cmd->callback([f] {
    const int code = Run(*f);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace magcal::cli
