// magcal field: the geomagnetic field (IGRF-14, WMM2025, or a coefficient file) at one point
// given by flags, or at every row of a CSV (a Unix filter, like GeographicLib's MagneticField).
// The table is workflow::WriteFieldPoint / WriteFieldTable's.
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/output_paths.h"
#include "magcal/workflow/tables/field_table.h"

namespace magcal::cli {
namespace {

struct FieldFlags {
  std::string model = "igrf";
  std::string date;
  std::optional<double> lat_deg, lon_deg, alt_km, radius_km;
  bool geocentric = false;
  bool strict = false;
  std::string input = "-";
  std::string output = "-";
};

void Run(const FieldFlags& f) {
  io::CheckOutputPaths({f.output}, {f.model, f.input});
  const field::MagneticModel model = field::MagneticModel::BuiltinOrFile(f.model);
  workflow::FieldTableOptions options;
  options.geocentric = f.geocentric;
  options.dates = f.strict ? field::DatePolicy::kError : field::DatePolicy::kAllow;
  options.date = f.date;
  // Written to a temporary and renamed at the end: a failure leaves no half-written file.
  io::AtomicOutputFile out(f.output);
  workflow::FieldTableSummary summary;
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
    summary = workflow::WriteFieldPoint(
        model, ParseDecimalYear(f.date, "--date"), *f.lat_deg, *f.lon_deg,
        f.geocentric ? *f.radius_km : f.alt_km.value_or(0.0), options, "--date/--lat/--lon", out);
  } else {
    io::CsvReader csv(f.input);  // "-" is stdin
    summary = workflow::WriteFieldTable(model, csv, options, out);
  }
  out.Commit();
  PrintWarnings(summary.warnings);
  if (summary.num_outside_validity > 0) {
    std::cerr << "magcal: note: --strict refuses dates outside the model's validity\n";
  }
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
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
