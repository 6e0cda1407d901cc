// magcal calibrate: CSV -> fitted calibration (JSON) + a summary a person reads.
#include <iostream>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/io/output_paths.h"
#include "magcal/workflow/calibrate/calibrate_job.h"
#include "magcal/workflow/file/calibration_json.h"
#include "progress_display.h"

namespace magcal::cli {
namespace {

struct CalibrateFlags {
  std::string input;
  std::string output;
  std::string level;
  std::string loss = "squared";
  double loss_scale_nT = 0.0;
  int max_iterations = 50;
  int threads = 0;  // 0: every hardware thread
  bool no_noise_bias_correction = false;
  DatasetFlags data;
  ProgressFlags progress;
  // Model terms (docs/estimation.md §7).
  bool time_shift = false;
  double time_shift_max_s = 2.0;
  std::string temperature_scale;  // channel name
  double temperature_ref_degC = std::numeric_limits<double>::quiet_NaN();
  bool drift = false;  // slow linear bias drift, nT/day
  double drift_t0_s = std::numeric_limits<double>::quiet_NaN();
  // Attitude-aided vector calibration (docs/estimation.md, "Attitude-aided vector calibration").
  bool vector = false;
  std::string attitude_columns;
  std::string attitude_convention;
  std::string attitude_frame = "ned";
  // Staged calibration (docs/cli.md "Staged calibration").
  std::string prior;             // calibration JSON whose values the held parameters take
  std::vector<std::string> fix;  // GROUPS or NAME[=VALUE], comma lists, repeatable
  // Parameters that change with time (docs/estimation.md, binned fit).
  std::string bins;        // day | week | month | a number of days
  std::string bin_column;  // a column whose values are the bins (pass id, data-set id)
  std::string per_bin = "bias";
};

/// The flags as a request of the calibrate job; the job validates it (RequestError names the
/// option, reported as a usage error on its flag).
workflow::CalibrateRequest RequestOf(const CalibrateFlags& f) {
  workflow::CalibrateRequest r;
  r.input = f.input;
  r.data = f.data.Resolve(/*require_reference=*/true);
  r.data.progress = f.progress.Callback();
  r.data.attitude_columns = SplitList(f.attitude_columns);
  r.data.attitude_convention = f.attitude_convention;
  r.data.attitude_frame = f.attitude_frame;
  r.level = f.level;
  try {
    r.fit.loss = ParseLossFunction(f.loss);
  } catch (const InputError& e) {
    throw CLI::ValidationError("--loss", e.message());
  }
  r.fit.loss_scale_nT = f.loss_scale_nT;
  r.fit.max_iterations = f.max_iterations;
  r.fit.num_threads = f.threads;
  r.fit.progress = r.data.progress;
  r.fit.estimate_time_shift = f.time_shift;
  r.fit.time_shift_max_s = f.time_shift_max_s;
  if (!f.temperature_scale.empty()) {
    r.fit.temperature_channel = f.temperature_scale;
    r.fit.estimate_temperature_scale = true;
  }
  r.fit.temperature_reference_degC = f.temperature_ref_degC;
  r.fit.estimate_bias_drift = f.drift;
  r.fit.bias_drift_reference_time_s = f.drift_t0_s;
  r.prior = f.prior;
  r.fix = f.fix;
  r.bins = f.bins;
  r.bin_column = f.bin_column;
  r.per_bin = f.per_bin;
  r.vector = f.vector;
  r.correct_noise_bias = !f.no_noise_bias_correction;
  return r;
}

/// The job, with its request errors as usage errors (exit 2) on the flag they name.
workflow::CalibrateOutcome RunJob(const workflow::CalibrateRequest& r) {
  try {
    return workflow::RunCalibrate(r);
  } catch (const workflow::RequestError& e) {
    throw CLI::ValidationError(workflow::OptionFlag(e.option()), e.CliMessage());
  }
}

void Run(const CalibrateFlags& f) {
  const workflow::CalibrateRequest request = RequestOf(f);
  try {
    request.Validate();
  } catch (const workflow::RequestError& e) {
    throw CLI::ValidationError(workflow::OptionFlag(e.option()), e.CliMessage());
  }
  io::CheckOutputPaths({f.output}, {f.input, request.data.telemetry_file, request.data.tle_file,
                                    request.data.ref_model, f.prior});
  const workflow::CalibrateOutcome out = RunJob(request);
  for (const auto& n : out.notes)
    std::cerr << "magcal: " << out.file.meta.input_file << ": " << n << "\n";
  PrintWarnings(out.warnings);
  const bool json_to_stdout = f.output == "-";
  std::ostream& human = json_to_stdout ? std::cerr : std::cout;
  human << out.summary;
  human.flush();
  if (!out.usable) {
    throw CommandFailure(out.refusal +
                         (f.output.empty() ? "" : "; nothing written to " + f.output));
  }
  if (!f.output.empty()) {
    workflow::WriteCalibrationJson(out.file, f.output);
    if (!json_to_stdout) std::cout << "\nCalibration written to " << f.output << "\n";
  } else {
    std::cerr << "magcal: note: no -o given, the calibration was not saved\n";
  }
}

/// One flag of a group: its name(s), the variable it sets and its help. A bool is a switch; a
/// list takes one value per occurrence (repeatable); the others take one value.
struct Flag {
  const char* name;
  std::variant<std::string*, double*, int*, bool*, std::vector<std::string>*> target;
  const char* help;
};

/// Adds `flags` to `cmd`, in order (the order of --help).
void AddFlagGroup(CLI::App* cmd, std::initializer_list<Flag> flags) {
  for (const Flag& flag : flags) {
    std::visit(
        [&](auto* target) {
          using T = std::remove_pointer_t<decltype(target)>;
          if constexpr (std::is_same_v<T, bool>) {
            cmd->add_flag(flag.name, *target, flag.help);
          } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
            cmd->add_option(flag.name, *target, flag.help)->expected(1);
          } else {
            cmd->add_option(flag.name, *target, flag.help);
          }
        },
        flag.target);
  }
}

}  // namespace

void AddCalibrateCommand(CLI::App& app) {
  auto f = std::make_shared<CalibrateFlags>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Fit a calibration from field magnitudes (no attitude needed) and write its JSON");
  cmd->add_option("input", f->input, "data CSV ('-' for stdin)")->required();
  cmd->add_option("-o,--output", f->output, "calibration JSON to write ('-' for stdout)");
  AddFlagGroup(  // the fit
      cmd,
      {{"--level", &f->level,
        "bias, bias-scale, constant, full, or all (compare them; the best by BIC is selected). "
        "Default: full with --aux, else constant"},
       {"--loss", &f->loss, "squared (default), huber or cauchy"},
       {"--loss-scale", &f->loss_scale_nT,
        "robust loss scale, nT (default 0: 2.5 x robust sigma of the start)"},
       {"--max-iterations", &f->max_iterations, "Levenberg-Marquardt iterations (50)"},
       {"--no-noise-bias-correction", &f->no_noise_bias_correction,
        "keep the noise bias of the magnitude fit (by default, when the residual's noise "
        "shrinks the scale factors by more than a tenth of their 1 sigma, the fit is made again "
        "against R + sigma^2/R; docs/estimation.md, \"Noise bias\")"},
       {"--threads", &f->threads,
        "threads for the fit's sums (0, the default: every hardware thread; the result does not "
        "depend on it beyond the last digits)"}});
  AddFlagGroup(  // model terms
      cmd, {{"--time-shift", &f->time_shift,
             "estimate the time shift tau (s) of the telemetry channels against the magnetometer "
             "(needs a time column and the full level)"},
            {"--time-shift-max", &f->time_shift_max_s,
             "bound of |tau| and of the start's profile over tau, s (2)"},
            {"--temperature-scale", &f->temperature_scale,
             "estimate scale factors linear in this temperature channel (degC; one of --aux)"},
            {"--temperature-ref", &f->temperature_ref_degC,
             "theta0 of --temperature-scale, degC (default: the channel's mean)"},
            {"--drift", &f->drift,
             "estimate a slow linear bias drift, bias(t) = b0 + drift * (t - t0) / 86400 (nT/day "
             "per axis; an alternative to --bins; needs a time column)"},
            {"--drift-t0", &f->drift_t0_s,
             "t0 of --drift, s in the data's time base (default: the mean sample time)"}});
  AddFlagGroup(  // attitude-aided vector calibration
      cmd, {{"--vector", &f->vector,
             "attitude-aided vector calibration: fit T, bias, S and the alignment rotation to the "
             "model's field vectors rotated by the attitude (needs --attitude-columns and "
             "--ref-model)"},
            {"--attitude-columns", &f->attitude_columns,
             "the four attitude quaternion columns in the file's order, e.g. qw,qx,qy,qz "
             "(scalar-first) or qx,qy,qz,qw (with --attitude-convention scalar-last)"},
            {"--attitude-convention", &f->attitude_convention,
             "comma list: scalar-first|scalar-last, body-to-ref|ref-to-body, hamilton|jpl (default "
             "scalar-first,body-to-ref,hamilton: PX4 vehicle_attitude.q)"},
            {"--attitude-frame", &f->attitude_frame,
             "frame the attitude rotates the body into: ned (default), ecef or teme"}});
  AddFlagGroup(  // staged calibration
      cmd,
      {{"--prior", &f->prior,
        "calibration JSON (e.g. a ground calibration) whose values the parameters held by --fix "
        "(and those the level does not fit) take; channels map by name"},
       {"--fix", &f->fix,
        "hold parameters: groups scale, angles, shape (= scale,angles), bias, channels at the "
        "--prior values, or NAME[=VALUE] (e.g. bias_x_nT=120, rho_rad); comma lists, "
        "repeatable. Example: --prior ground.json --fix shape,bias fits only S"}});
  AddFlagGroup(  // parameters that change with time
      cmd,
      {{"--bins", &f->bins,
        "parameters that change with time: bins of day, week (ISO), month (UTC) or a number of "
        "days; the --per-bin groups are fitted per bin, the rest shared (needs a time column)"},
       {"--bin-column", &f->bin_column,
        "bins by the values of this column (a pass or data-set id) instead of time"},
       {"--per-bin", &f->per_bin,
        "parameter groups fitted per bin with --bins/--bin-column: comma list of scale, angles, "
        "shape, bias, channels (default bias)"}});
  f->data.Register(cmd, /*reference=*/true);
  f->progress.Register(cmd);
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
