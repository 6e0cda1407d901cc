// magcal orbit: a TLE propagated with SGP4 over a time span -> CSV of time, TEME and ECEF
// position, geodetic latitude/longitude/altitude and the model field (NED, F) there.
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/orbit/tle.h"
#include "magcal/workflow/tables/orbit_table.h"

namespace magcal::cli {
namespace {

struct OrbitFlags {
  std::string tle;
  std::string sat;
  std::string start;
  std::string end;
  double step_s = 60.0;
  std::string model = "igrf";
  bool velocity = false;
  bool strict = false;
  std::string output = "-";
};

void Run(const OrbitFlags& f) {
  io::CheckOutputPaths({f.output}, {f.tle, f.model});
  const std::vector<orbit::Tle> sets = orbit::ReadTleFile(f.tle);
  const orbit::Tle& tle = orbit::SelectTle(sets, f.sat, f.tle);
  workflow::OrbitTableOptions options;
  options.start_unix_s = f.start.empty() ? std::nan("") : ParseIso8601Utc(f.start, "--start");
  options.end_unix_s = f.end.empty() ? std::nan("") : ParseIso8601Utc(f.end, "--end");
  options.step_s = f.step_s;
  options.velocity = f.velocity;
  options.dates = f.strict ? field::DatePolicy::kError : field::DatePolicy::kAllow;
  std::optional<field::MagneticModel> model;
  if (f.model != "none") model.emplace(field::MagneticModel::BuiltinOrFile(f.model));
  io::AtomicOutputFile out(f.output);
  const workflow::OrbitTableSummary s =
      workflow::WriteOrbitTable(tle, model ? &*model : nullptr, options, f.tle, out);
  out.Commit();
  PrintWarnings(s.warnings);
  if (s.outside_validity) {
    std::cerr << "magcal: note: --strict refuses dates outside the model's validity\n";
  }
}

}  // namespace

void AddOrbitCommand(CLI::App& app) {
  auto f = std::make_shared<OrbitFlags>();
  CLI::App* cmd = app.add_subcommand(
      "orbit",
      "Propagate a TLE with SGP4/SDP4: CSV of time, TEME and ECEF position (km), geodetic "
      "lat/lon (deg) and altitude (km), and the model field there (NED and F, nT)");
  cmd->add_option("--tle", f->tle, "TLE file (two- or three-line sets, one or many)")->required();
  cmd->add_option("--sat", f->sat,
                  "satellite name or catalogue number (required if the file holds several sets)");
  cmd->add_option("--start", f->start, "first time, ISO 8601 UTC (default: the TLE epoch)");
  cmd->add_option("--end", f->end, "last time, ISO 8601 UTC (default: one orbital period later)");
  cmd->add_option("--step", f->step_s, "time step, seconds (default 60)")
      ->check(CLI::Validator(
          [](std::string& text) {
            double v = 0.0;
            try {
              v = std::stod(text);
            } catch (const std::exception&) {
              return std::string("expected a number of seconds, found '") + text + "'";
            }
            return v > 0.0 && std::isfinite(v) ? std::string()
                                               : std::string("the step must be > 0 seconds");
          },
          "SECONDS > 0"));
  cmd->add_option("--model", f->model,
                  "geomagnetic model: igrf, wmm, a coefficient file, or none (default igrf)");
  cmd->add_flag("--velocity", f->velocity, "also write TEME and ECEF velocities (km/s)");
  cmd->add_flag("--strict", f->strict, "refuse dates outside the model's validity");
  cmd->add_option("-o,--output", f->output, "output CSV (default: stdout)");
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
