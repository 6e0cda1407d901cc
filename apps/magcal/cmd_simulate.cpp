// magcal simulate: a RAX-like pass with known truth -> CSV + truth JSON.
#include <functional>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/orbit/tle.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/file/calibration_json.h"
#include "magcal/workflow/simulate/pass_config_json.h"
#include "magcal/workflow/simulate/simulated_csv.h"

namespace magcal::cli {
namespace {

struct SimulateFlags {
  std::string output = "-";
  std::string truth_output;
  std::string config_file;
  bool print_config = false;
  sim::PassConfig c;  // flag values (applied only if given)
  std::string start_utc;
  std::vector<double> inertia, rate0, sun, bias, drift, scale, angles_deg, temp_scale_ppm,
      temp_offset, misalignment_deg;
  std::string channels;
  std::string field;
  std::string tle, sat;
  bool circular = false;
  CLI::Option* start_option = nullptr;
  std::vector<CLI::Option*> circular_options;  // --circular-orbit and the orbit's elements
  std::vector<std::pair<CLI::Option*, std::function<void(sim::PassConfig&)>>> setters;
};

Eigen::Vector3d V3(const std::vector<double>& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// The settings: the defaults, then the --config file, then the flags given.
sim::PassConfig Settings(const SimulateFlags& f) {
  sim::PassConfig config;
  if (!f.config_file.empty()) config = workflow::ReadPassConfigJson(f.config_file, config);
  const CLI::Option* circular_flag = nullptr;
  for (const CLI::Option* o : f.circular_options) {
    if (o->count() > 0) circular_flag = o;
  }
  if (circular_flag && !f.tle.empty()) {
    throw CLI::ValidationError(circular_flag->get_name(),
                               "describes the circular orbit, which --tle replaces: give one");
  }
  if (circular_flag) {
    config.tle_line1.clear();
    config.tle_line2.clear();
  }
  if (!f.tle.empty()) {
    const std::vector<orbit::Tle> sets = orbit::ReadTleFile(f.tle);
    const orbit::Tle& tle = orbit::SelectTle(sets, f.sat, f.tle);
    config.tle_line1 = tle.line1;
    config.tle_line2 = tle.line2;
    if (f.start_option->count() == 0) config.start_unix_s = tle.epoch_unix_s;
  }
  if (!f.field.empty()) config.field_model = f.field;
  for (const auto& [opt, set] : f.setters) {
    if (opt->count() > 0) set(config);
  }
  std::string why;
  if (!config.IsValid(&why)) throw InputError("invalid simulation settings: " + why);
  return config;
}

void Run(const SimulateFlags& f) {
  const sim::PassConfig config = Settings(f);
  if (f.print_config) {
    io::CheckOutputPaths({f.output}, {f.config_file});
    io::AtomicOutputFile out(f.output);
    out.Write(workflow::PassConfigToJsonText(config));
    out.Commit();
    return;
  }
  std::string truth_path = f.truth_output;
  if (truth_path.empty() && f.output != "-") {
    const std::string& o = f.output;
    const bool csv = o.size() > 4 && o.compare(o.size() - 4, 4, ".csv") == 0;
    truth_path = (csv ? o.substr(0, o.size() - 4) : o) + ".truth.json";
  }
  // Neither output replaces an input or the other output.
  if (f.output == "-" && truth_path == "-") {
    throw CLI::ValidationError("--truth", "the CSV already goes to stdout: give --truth a file");
  }
  io::CheckOutputPaths({f.output, truth_path}, {f.config_file, f.tle, f.field});
  PrintWarnings(workflow::SimulationWarnings(config));
  const sim::SimulatedPass pass = sim::SimulatePass(config);

  // Both files are complete before either appears.
  io::AtomicOutputFile csv(f.output);
  workflow::WriteSimulatedCsv(pass, csv);
  std::unique_ptr<io::AtomicOutputFile> truth;
  if (!truth_path.empty()) {
    std::vector<std::string> units(pass.data.aux_names.size(), "A");
    if (config.temperature_swing_degC > 0) units.back() = "degC";
    workflow::CalibrationFile tf = workflow::MakeTruthFile(pass.truth, pass.data.aux_names, units);
    tf.levels[0].time_shift_s = pass.time_shift_s;
    tf.levels[0].temperature_scale_per_degC = pass.temperature_scale_per_degC;
    if (config.temperature_swing_degC > 0) {
      tf.levels[0].temperature_channel = config.temperature_channel_name;
      tf.levels[0].temperature_reference_degC = pass.temperature_reference_degC;
    }
    // The alignment the simulated attitude (q_teme_from_body columns) refers to.
    tf.levels[0].alignment.estimated = pass.misalignment_rad.norm() > 0;
    tf.levels[0].alignment.rotation_rad = pass.misalignment_rad;
    tf.levels[0].alignment.reference_frame = "teme";
    tf.levels[0].alignment.attitude_convention = "scalar-first,body-to-ref,hamilton";
    tf.meta.input_file = f.output == "-" ? "<stdout>" : f.output;
    tf.meta.field_columns = {"bx_nT", "by_nT", "bz_nT"};
    tf.meta.reference_detail = "bref_nT (simulated |B|, noise floor " +
                               std::to_string(pass.noise_floor_nT) + " nT per axis)";
    tf.levels[0].num_samples = pass.data.size();
    if (pass.bias_drift_nT_per_day.cwiseAbs().maxCoeff() > 0) {
      // A drifting bias: the truth per UTC day (the bias at the mean time of the day's samples).
      tf.bins = workflow::DriftTruthBins(pass.truth, pass.bias_drift_nT_per_day,
                                         config.start_unix_s, pass.data.time_s);
    }
    truth = std::make_unique<io::AtomicOutputFile>(truth_path);
    truth->Write(workflow::CalibrationToJsonText(tf));
  }
  io::CommitAll({&csv, truth.get()});
  std::cerr << "magcal simulate: " << pass.data.size() << " samples, seed " << config.seed
            << ", noise floor " << pass.noise_floor_nT << " nT per axis"
            << (truth_path.empty() ? "" : "; truth in " + truth_path) << "\n";
}

/// The pass: seed, start, duration, rate and the circular orbit's elements.
void AddPassOptions(CLI::App* cmd, SimulateFlags* fp) {
  auto& s = fp->setters;
  auto& c = fp->c;
  s.emplace_back(cmd->add_option("--seed", c.seed, "random seed (default 1)"),
                 [fp](sim::PassConfig& p) { p.seed = fp->c.seed; });
  fp->start_option =
      cmd->add_option("--start", fp->start_utc,
                      "start time, ISO 8601 UTC or Unix s (default 2010-12-01T00:00:00Z, the "
                      "built-in TLE's epoch; with --tle, that TLE's epoch)");
  s.emplace_back(fp->start_option, [fp](sim::PassConfig& p) {
    try {
      p.start_unix_s = ParseTimeSeconds(fp->start_utc, "--start");
    } catch (const InputError& e) {
      throw CLI::ValidationError("--start", e.message());
    }
  });
  s.emplace_back(cmd->add_option("--duration", c.duration_s, "duration, s (default 9000)"),
                 [fp](sim::PassConfig& p) { p.duration_s = fp->c.duration_s; });
  s.emplace_back(cmd->add_option("--rate", c.rate_hz, "sample rate, Hz (default 1)"),
                 [fp](sim::PassConfig& p) { p.rate_hz = fp->c.rate_hz; });
  auto circular = [fp, &s](CLI::Option* o, std::function<void(sim::PassConfig&)> set) {
    fp->circular_options.push_back(o);
    s.emplace_back(o, std::move(set));
  };
  circular(cmd->add_option("--altitude-km", c.altitude_km,
                           "circular orbit: altitude above the equatorial radius, km (650)"),
           [fp](sim::PassConfig& p) { p.altitude_km = fp->c.altitude_km; });
  circular(cmd->add_option("--inclination-deg", c.inclination_deg,
                           "circular orbit: inclination, deg (72)"),
           [fp](sim::PassConfig& p) { p.inclination_deg = fp->c.inclination_deg; });
  circular(cmd->add_option("--raan-deg", c.raan_deg,
                           "circular orbit: right ascension of the node, deg (30)"),
           [fp](sim::PassConfig& p) { p.raan_deg = fp->c.raan_deg; });
  circular(cmd->add_option("--arg-latitude0-deg", c.arg_latitude0_deg,
                           "circular orbit: argument of latitude at the start, deg (0)"),
           [fp](sim::PassConfig& p) { p.arg_latitude0_deg = fp->c.arg_latitude0_deg; });
}

/// The attitude dynamics, the panel currents, the noise and the channels.
void AddAttitudeAndCurrentOptions(CLI::App* cmd, SimulateFlags* fp) {
  auto& s = fp->setters;
  auto& c = fp->c;
  s.emplace_back(cmd->add_option("--inertia", fp->inertia, "principal inertia Ixx,Iyy,Izz, kg m^2")
                     ->delimiter(',')
                     ->expected(3),
                 [fp](sim::PassConfig& p) { p.inertia_kg_m2 = V3(fp->inertia); });
  s.emplace_back(cmd->add_option("--body-rate-deg-s", fp->rate0, "initial body rate x,y,z, deg/s")
                     ->delimiter(',')
                     ->expected(3),
                 [fp](sim::PassConfig& p) { p.body_rate0_deg_s = V3(fp->rate0); });
  s.emplace_back(cmd->add_option("--sun-eci", fp->sun, "sun direction x,y,z (inertial)")
                     ->delimiter(',')
                     ->expected(3),
                 [fp](sim::PassConfig& p) { p.sun_eci = V3(fp->sun); });
  s.emplace_back(cmd->add_option("--panel-current-max", c.panel_current_max_A,
                                 "panel current facing the sun, A (0.5)"),
                 [fp](sim::PassConfig& p) { p.panel_current_max_A = fp->c.panel_current_max_A; });
  s.emplace_back(
      cmd->add_option("--panel-current-noise", c.panel_current_noise_A,
                      "current noise 1 sigma, A (0.002)"),
      [fp](sim::PassConfig& p) { p.panel_current_noise_A = fp->c.panel_current_noise_A; });
  s.emplace_back(
      cmd->add_option("--noise-nT", c.noise_nT, "magnetometer white noise per axis, nT (60)"),
      [fp](sim::PassConfig& p) { p.noise_nT = fp->c.noise_nT; });
  s.emplace_back(cmd->add_option("--quantization-nT", c.quantization_nT,
                                 "output resolution, nT (128; 0 for none)"),
                 [fp](sim::PassConfig& p) { p.quantization_nT = fp->c.quantization_nT; });
  s.emplace_back(cmd->add_option("--channels", fp->channels,
                                 "channel names (four panels; default i_px,i_nx,i_py,i_ny)"),
                 [fp](sim::PassConfig& p) {
                   p.channel_names = SplitList(fp->channels);
                   if (p.channel_names.size() != static_cast<std::size_t>(p.truth.num_channels())) {
                     throw CLI::ValidationError("--channels",
                                                "needs as many names as the truth has "
                                                "S columns (" +
                                                    std::to_string(p.truth.num_channels()) + ")");
                   }
                 });
}

/// The sensor's truth: bias, drift, scale, angles, the model terms and the misalignment.
void AddTruthOptions(CLI::App* cmd, SimulateFlags* fp) {
  auto& s = fp->setters;
  auto& c = fp->c;
  s.emplace_back(cmd->add_option("--bias-nT", fp->bias, "truth hard-iron bias x,y,z, nT")
                     ->delimiter(',')
                     ->expected(3),
                 [fp](sim::PassConfig& p) { p.truth.bias_nT = V3(fp->bias); });
  s.emplace_back(cmd->add_option("--bias-drift-nT-per-day", fp->drift,
                                 "truth bias drift x,y,z, nT/day: bias(t) = bias + drift * days "
                                 "since the start (truth JSON: the bias per UTC day in \"bins\")")
                     ->delimiter(',')
                     ->expected(3),
                 [fp](sim::PassConfig& p) { p.bias_drift_nT_per_day = V3(fp->drift); });
  s.emplace_back(cmd->add_option("--scale", fp->scale, "truth scale factors a,b,c")
                     ->delimiter(',')
                     ->expected(3),
                 [fp](sim::PassConfig& p) {
                   p.truth.a = fp->scale[0];
                   p.truth.b = fp->scale[1];
                   p.truth.c = fp->scale[2];
                 });
  s.emplace_back(
      cmd->add_option("--angles-deg", fp->angles_deg, "truth non-orthogonality rho,phi,lambda, deg")
          ->delimiter(',')
          ->expected(3),
      [fp](sim::PassConfig& p) {
        p.truth.rho = fp->angles_deg[0] * kRadPerDeg;
        p.truth.phi = fp->angles_deg[1] * kRadPerDeg;
        p.truth.lambda = fp->angles_deg[2] * kRadPerDeg;
      });
  // Model terms (docs/estimation.md §7); their truth goes to the truth JSON's "terms".
  s.emplace_back(cmd->add_option("--time-shift", c.time_shift_s,
                                 "magnetometer sees the currents of t - tau, s (default 0)"),
                 [fp](sim::PassConfig& p) { p.time_shift_s = fp->c.time_shift_s; });
  s.emplace_back(
      cmd->add_option("--temperature-swing", c.temperature_swing_degC,
                      "add a temperature channel with this peak-to-peak orbital "
                      "swing, degC (default 0: none)"),
      [fp](sim::PassConfig& p) { p.temperature_swing_degC = fp->c.temperature_swing_degC; });
  s.emplace_back(
      cmd->add_option("--temperature-scale-ppm", fp->temp_scale_ppm,
                      "truth scale coefficients k_x,k_y,k_z, ppm/degC")
          ->delimiter(',')
          ->expected(3),
      [fp](sim::PassConfig& p) { p.temperature_scale_per_degC = V3(fp->temp_scale_ppm) * 1e-6; });
  s.emplace_back(
      cmd->add_option("--temperature-offset-nT", fp->temp_offset,
                      "truth offset per degC x,y,z, nT/degC")
          ->delimiter(',')
          ->expected(3),
      [fp](sim::PassConfig& p) { p.temperature_offset_nT_per_degC = V3(fp->temp_offset); });
  s.emplace_back(
      cmd->add_option("--misalignment-deg", fp->misalignment_deg,
                      "rotation vector x,y,z (deg) of the magnetometer axes against the body "
                      "(attitude) axes, R_sensor_from_body = exp([theta]x) (default 0)")
          ->delimiter(',')
          ->expected(3),
      [fp](sim::PassConfig& p) { p.misalignment_deg = V3(fp->misalignment_deg); });
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto f = std::make_shared<SimulateFlags>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Simulate a RAX-like pass (orbit, field, tumbling, panel currents, sensor errors)");
  cmd->add_option("-o,--output", f->output, "CSV output file (default: stdout)");
  cmd->add_option("--truth", f->truth_output,
                  "truth JSON (calibration schema; default: OUTPUT with .truth.json)");
  cmd->add_option("--config", f->config_file, "JSON of simulation settings (flags override it)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--field", f->field,
                  "Earth's field: igrf (IGRF-14, default), wmm (WMM2025), dipole (a tilted "
                  "dipole close to IGRF 2010) or a coefficient file");
  cmd->add_option("--tle", f->tle,
                  "TLE file: SGP4 on its set instead of the built-in RAX-like one (--start "
                  "defaults to its epoch)");
  cmd->add_option("--sat", f->sat, "with --tle: satellite name or catalogue number");
  f->circular_options.push_back(cmd->add_flag(
      "--circular-orbit", f->circular,
      "a circular orbit (the four flags below) instead of SGP4 on a TLE; any of them selects it"));
  cmd->add_flag("--print-config", f->print_config,
                "print the effective settings as JSON (for --config) and exit");
  // The setters live inside *f, so they hold a plain pointer: a shared_ptr copy would be a cycle
  // (f -> setters -> f) that is never freed. The subcommand's callback below keeps f alive.
  SimulateFlags* const fp = f.get();
  AddPassOptions(cmd, fp);
  AddAttitudeAndCurrentOptions(cmd, fp);
  AddTruthOptions(cmd, fp);
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
