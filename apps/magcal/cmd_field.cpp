// magcal field: the geomagnetic field (IGRF-14, WMM2025, or a coefficient file) at one point
// given by flags, or at every row of a CSV (a Unix filter, like GeographicLib's MagneticField).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"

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

double ParseCell(const std::string& text, const std::string& source, std::size_t line,
                 const std::string& column) {
  double v = 0.0;
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v)) {
    throw InputError("expected a number, found '" + text + "'", source, line, column);
  }
  return v;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cur;
  auto flush = [&] {
    const auto b = cur.find_first_not_of(" \t\r");
    const auto e = cur.find_last_not_of(" \t\r");
    cells.push_back(b == std::string::npos ? std::string() : cur.substr(b, e - b + 1));
    cur.clear();
  };
  for (char c : line) {
    if (c == ',') {
      flush();
    } else {
      cur.push_back(c);
    }
  }
  flush();
  return cells;
}

class Evaluator {
 public:
  Evaluator(const field::MagneticModel& model, const FieldFlags& f, std::ostream& out)
      : model_(model), f_(f), out_(out) {}

  // Prints the header once (before the first row, or at the end if there is none).
  void Header() {
    if (header_done_) return;
    header_done_ = true;
    out_ << "year,lat_deg,lon_deg," << (f_.geocentric ? "r_km" : "alt_km")
         << ",x_nT,y_nT,z_nT,f_nT,h_nT,d_deg,i_deg,xdot_nT_per_yr,ydot_nT_per_yr,zdot_nT_per_yr,"
            "fdot_nT_per_yr,hdot_nT_per_yr,ddot_deg_per_yr,idot_deg_per_yr\n";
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
    out_ << buf;
  }

  long num_outside() const { return num_outside_; }

 private:
  const field::MagneticModel& model_;
  const FieldFlags& f_;
  std::ostream& out_;
  long num_outside_ = 0;
  bool header_done_ = false;
};

int FindColumn(const std::vector<std::string>& header, std::initializer_list<const char*> names) {
  for (const char* n : names) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == n) return static_cast<int>(i);
    }
  }
  return -1;
}

void RunCsv(std::istream& in, const std::string& source, const FieldFlags& f, Evaluator& ev) {
  std::string line;
  std::size_t number = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") != std::string::npos && line[0] != '#') break;
  }
  header = SplitCsv(line);
  if (header.empty() || header[0].empty()) {
    throw InputError(
        "expected a header line naming the columns (year or time, lat_deg, "
        "lon_deg, alt_km or r_km)",
        source, number);
  }
  const int c_year = FindColumn(header, {"year", "decimal_year"});
  const int c_time = FindColumn(header, {"time", "date", "time_utc", "t_unix_s", "unix_s"});
  const int c_lat = FindColumn(header, {"lat_deg", "lat"});
  const int c_lon = FindColumn(header, {"lon_deg", "lon"});
  const int c_h = f.geocentric ? FindColumn(header, {"r_km", "radius_km"})
                               : FindColumn(header, {"alt_km", "height_km", "h_km", "alt"});
  auto missing = [&](const char* what) {
    throw InputError(std::string("no ") + what + " column in the header", source, number);
  };
  if (c_lat < 0) missing("lat_deg");
  if (c_lon < 0) missing("lon_deg");
  if (c_h < 0) missing(f.geocentric ? "r_km" : "alt_km");
  std::optional<double> fixed_year;
  if (c_year < 0 && c_time < 0) {
    if (f.date.empty()) missing("year or time (or give --date)");
    fixed_year = ParseYear(f.date, "--date");
  }
  while (std::getline(in, line)) {
    ++number;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size()) {
      throw InputError("expected " + std::to_string(header.size()) + " cells, found " +
                           std::to_string(cells.size()),
                       source, number);
    }
    double year;
    if (fixed_year) {
      year = *fixed_year;
    } else if (c_year >= 0) {
      year = ParseYear(cells[c_year], source, number, header[c_year]);
    } else {
      year = DecimalYearFromUnix(ParseTimeSeconds(cells[c_time], source));
    }
    const double lat = ParseCell(cells[c_lat], source, number, header[c_lat]);
    const double lon = ParseCell(cells[c_lon], source, number, header[c_lon]);
    const double h = ParseCell(cells[c_h], source, number, header[c_h]);
    try {
      ev.Row(year, lat, lon, h, source + ":" + std::to_string(number));
    } catch (const InputError& e) {
      throw InputError(e.message(), source, number, e.column());
    }
  }
}

int Run(const FieldFlags& f) {
  const field::MagneticModel model = field::MagneticModel::BuiltinOrFile(f.model);
  std::ofstream file;
  if (f.output != "-") {
    file.open(f.output);
    if (!file) throw InputError("cannot write the output file", f.output);
  }
  std::ostream& out = f.output == "-" ? std::cout : file;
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
  } else if (f.input == "-") {
    RunCsv(std::cin, "<stdin>", f, ev);
  } else {
    std::ifstream in(f.input);
    if (!in) throw InputError("cannot open the input file", f.input);
    RunCsv(in, f.input, f, ev);
  }
  ev.Header();  // an empty CSV still gets its header
  out.flush();
  if (!out) throw InputError("writing the output failed", f.output == "-" ? "<stdout>" : f.output);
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
