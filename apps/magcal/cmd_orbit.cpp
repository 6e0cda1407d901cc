// magcal orbit: a TLE propagated with SGP4 over a time span -> CSV of time, TEME and ECEF
// position, geodetic latitude/longitude/altitude and the model field (NED, F) there.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"
#include "magcal/orbit/track.h"

namespace magcal::cli {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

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
  const orbit::Sgp4 sgp4(tle);
  if (sgp4.init_status() != orbit::Sgp4Status::kOk)
    throw InputError(std::string("SGP4 cannot use this element set: ") +
                         orbit::Sgp4StatusMessage(sgp4.init_status()),
                     f.tle);

  const double start = f.start.empty() ? tle.epoch_unix_s : ParseIso8601Utc(f.start, "--start");
  // Default span: one orbital period.
  const double period_s = 86400.0 / tle.mean_motion_rev_day;
  const double end = f.end.empty() ? start + period_s : ParseIso8601Utc(f.end, "--end");
  const std::vector<orbit::TrackPoint> track = orbit::SampleTrack(sgp4, start, end, f.step_s);

  std::optional<field::MagneticModel> model;
  if (f.model != "none") model.emplace(field::MagneticModel::BuiltinOrFile(f.model));

  // Warn once (or refuse with --strict) for dates outside the model's validity.
  if (model) {
    for (double t : {track.front().unix_s, track.back().unix_s}) {
      const double year = DecimalYearFromUnix(t);
      if (!model->IsValidAt(year)) {
        model->CheckDate(year, f.strict ? field::DatePolicy::kError : field::DatePolicy::kAllow,
                         "--start/--end");
        std::cerr << "magcal: warning: " << FormatIso8601Utc(t, 0) << " is outside "
                  << model->name() << "'s validity (" << model->valid_from_year() << " to "
                  << model->valid_to_year() << "); the model is extrapolated (--strict refuses)\n";
        break;
      }
    }
  }
  // A TLE is a fit to a few days of tracking: warn when far from its epoch.
  const double days_from_epoch =
      std::max(std::abs(start - tle.epoch_unix_s), std::abs(end - tle.epoch_unix_s)) / 86400.0;
  if (days_from_epoch > 30.0)
    std::cerr << "magcal: warning: propagating " << std::lround(days_from_epoch)
              << " days from the TLE epoch " << FormatIso8601Utc(tle.epoch_unix_s, 0)
              << "; SGP4 errors grow by about a kilometre per day\n";

  io::AtomicOutputFile out(f.output);
  std::string header =
      "time_utc,unix_s,x_teme_km,y_teme_km,z_teme_km,x_ecef_km,y_ecef_km,z_ecef_km,lat_deg,"
      "lon_deg,alt_km";
  if (f.velocity)
    header += ",vx_teme_km_s,vy_teme_km_s,vz_teme_km_s,vx_ecef_km_s,vy_ecef_km_s,vz_ecef_km_s";
  if (model) header += ",bn_nT,be_nT,bd_nT,f_nT";
  out.Write(header + "\n");
  char buf[512];
  for (const orbit::TrackPoint& p : track) {
    std::string row = FormatIso8601Utc(p.unix_s, 3);
    std::snprintf(buf, sizeof buf, ",%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.8f,%.8f,%.6f", p.unix_s,
                  p.r_teme_km.x(), p.r_teme_km.y(), p.r_teme_km.z(), p.r_ecef_km.x(),
                  p.r_ecef_km.y(), p.r_ecef_km.z(), p.geodetic.lat_rad * kRadToDeg,
                  std::remainder(p.geodetic.lon_rad * kRadToDeg, 360.0), p.geodetic.height_km);
    row += buf;
    if (f.velocity) {
      std::snprintf(buf, sizeof buf, ",%.9f,%.9f,%.9f,%.9f,%.9f,%.9f", p.v_teme_km_s.x(),
                    p.v_teme_km_s.y(), p.v_teme_km_s.z(), p.v_ecef_km_s.x(), p.v_ecef_km_s.y(),
                    p.v_ecef_km_s.z());
      row += buf;
    }
    if (model) {
      const field::FieldElements e = model->Evaluate(DecimalYearFromUnix(p.unix_s), p.geodetic);
      std::snprintf(buf, sizeof buf, ",%.3f,%.3f,%.3f,%.3f", e.x_nT, e.y_nT, e.z_nT, e.f_nT);
      row += buf;
    }
    out.Write(row + "\n");
  }
  out.Commit();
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
