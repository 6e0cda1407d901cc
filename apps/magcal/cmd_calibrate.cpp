// magcal calibrate: CSV -> fitted calibration (JSON) + a summary a person reads.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <variant>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/io/output_paths.h"
#include "magcal/workflow/calibration_json.h"
#include "magcal/workflow/calibration_summary.h"
#include "magcal/workflow/dataset_reader.h"
#include "magcal/workflow/plausibility.h"
#include "magcal/workflow/staged_fit.h"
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

/// The attitude flags into the data set options (usage errors: exit 2).
void ApplyAttitudeFlags(const CalibrateFlags& f, workflow::DatasetOptions* o) {
  if (!f.vector) {
    if (!f.attitude_columns.empty()) {
      throw CLI::ValidationError("--attitude-columns", "is used by --vector only");
    }
    return;
  }
  if (f.attitude_columns.empty()) {
    throw CLI::ValidationError("--vector", "needs --attitude-columns (e.g. qw,qx,qy,qz)");
  }
  if (o->reference != workflow::ReferenceSource::kModel) {
    throw CLI::ValidationError("--vector",
                               "needs --ref-model (the reference is the model's field vector)");
  }
  o->attitude_columns = SplitList(f.attitude_columns);
  o->attitude_convention = f.attitude_convention;
  o->attitude_frame = f.attitude_frame;
  std::string why;
  if (!o->IsValid(&why)) throw CLI::ValidationError("--attitude-*", why);
}

/// The fit: the vector fit with --vector, else the scalar fit of one level or of all.
std::vector<FitResult> Fit(const CalibrateFlags& f, const workflow::LoadedDataset& loaded,
                           const FitOptions& fit, bool all) {
  if (!f.vector) {
    if (all) return CompareModelLevels(loaded.data, fit);
    return {Calibrate(loaded.data, fit)};
  }
  VectorFitOptions vo;
  vo.scalar = fit;
  if (all) {
    std::vector<FitResult> out;
    for (VectorFitResult& v : CompareVectorLevels(loaded.data, loaded.attitude, vo)) {
      out.push_back(std::move(v.fit));
    }
    return out;
  }
  return {CalibrateVector(loaded.data, loaded.attitude, vo).fit};
}

/// The bins the flags ask for (none: nullopt). Usage errors (exit 2) for contradictory flags.
std::optional<BinSpec> BinSpecOf(const CalibrateFlags& f, const workflow::DatasetOptions& opts,
                                 bool all) {
  if (f.bins.empty() && f.bin_column.empty()) return std::nullopt;
  if (!f.bins.empty() && !f.bin_column.empty()) {
    throw CLI::ValidationError("--bins", "give --bins or --bin-column, not both");
  }
  if (all) throw CLI::ValidationError("--bins", "a binned fit needs one --level, not all");
  BinSpec spec;
  if (!f.bin_column.empty()) {
    spec.kind = BinKind::kColumn;
    spec.column = f.bin_column;
    if (std::find(opts.aux_columns.begin(), opts.aux_columns.end(), f.bin_column) !=
        opts.aux_columns.end()) {
      throw CLI::ValidationError("--bin-column", "'" + f.bin_column + "' is also a --aux channel");
    }
  } else {
    spec = BinSpec::Parse(f.bins);
    if (spec.kind == BinKind::kColumn) {
      throw CLI::ValidationError(
          "--bins", "'" + f.bins + "': expected day, week, month or a number of days (bins by a "
                    "column: --bin-column NAME)");
    }
  }
  std::string why;
  if (!spec.IsValid(&why)) throw CLI::ValidationError("--bins", why);
  return spec;
}

/// The binned fit: the bin column taken out of the channels, the bins assigned, the joint fit.
workflow::CalibrationBins FitBinned(const CalibrateFlags& f, const BinSpec& spec,
                                    const FitOptions& fit, workflow::LoadedDataset* loaded,
                                    std::vector<FitResult>* levels) {
  BinnedFitOptions bo;
  bo.fit = fit;
  bo.per_bin = ParseParameterGroups(f.per_bin);
  std::string why;
  if (!bo.IsValid(&why)) throw CLI::ValidationError("--bins", why);
  Eigen::VectorXd column;
  if (spec.kind == BinKind::kColumn) column = workflow::TakeChannel(loaded, spec.column);
  const BinAssignment bins = workflow::AssignDatasetBins(loaded->data, spec, column);
  const BinnedFitResult r = CalibrateBinned(loaded->data, bins, bo);
  levels->push_back(r.fit);
  return workflow::CalibrationBins::FromFit(r);
}

/// The --fix items; a malformed value is a usage error.
workflow::FixRequest ParseFixFlags(const CalibrateFlags& f) {
  try {
    return workflow::ParseFixItems(f.fix);
  } catch (const InputError& e) {
    throw CLI::ValidationError("--fix", e.message());
  }
}

/// Sets the prior, held groups and fixed parameters on `fit` for the loaded data; returns what
/// the calibration file records. Unknown --fix names are a usage error listing the valid ones.
workflow::StagedFitRecord ApplyStagedFlags(const CalibrateFlags& f, const workflow::FixRequest& fix,
                                           const workflow::LoadedDataset& loaded, FitOptions* fit) {
  if (f.prior.empty() && f.fix.empty()) return {};
  const std::vector<std::string> unknown = workflow::UnknownFixedNames(fix, loaded.data.aux_names);
  if (!unknown.empty()) {
    std::string valid = "scale, angles, shape, bias, channels";
    for (const auto& n : workflow::FixableParameterNames(loaded.data.aux_names)) valid += ", " + n;
    throw CLI::ValidationError("--fix", "'" + unknown.front() +
                                            "' is neither a parameter group nor a parameter of "
                                            "this model; valid: " +
                                            valid);
  }
  workflow::StagedFit st =
      workflow::PrepareStagedFit(f.prior, fix, loaded.data, loaded.meta.channel_units, fit);
  PrintWarnings(st.warnings);
  std::string why;
  if (!fit->IsValid(&why)) throw CLI::ValidationError("--prior/--fix", why);
  return st.record;
}

void ApplyTermFlags(const CalibrateFlags& f, FitOptions* fit) {
  fit->estimate_time_shift = f.time_shift;
  fit->time_shift_max_s = f.time_shift_max_s;
  if (!f.temperature_scale.empty()) {
    fit->temperature_channel = f.temperature_scale;
    fit->estimate_temperature_scale = true;
  }
  fit->temperature_reference_degC = f.temperature_ref_degC;
  fit->estimate_bias_drift = f.drift;
  fit->bias_drift_reference_time_s = f.drift_t0_s;
}

/// The estimated terms, one line each (nothing when no term is on).
void PrintTerms(const FitResult& r, std::ostream& os) {
  if (r.time_shift_sigma_s > 0) {
    os << "Time shift (magnetometer vs telemetry): tau = " << r.time_shift_s << " +/- "
       << r.time_shift_sigma_s << " s\n";
  }
  if (r.temperature_scale_sigma_per_degC.maxCoeff() > 0) {
    const Eigen::Vector3d k = r.temperature_scale_per_degC * 1e6;
    const Eigen::Vector3d s = r.temperature_scale_sigma_per_degC * 1e6;
    os << "Temperature scale (channel " << r.temperature_channel << ", theta0 "
       << r.temperature_reference_degC << " degC): k = (" << k[0] << " +/- " << s[0] << ", " << k[1]
       << " +/- " << s[1] << ", " << k[2] << " +/- " << s[2] << ") ppm/degC\n";
  }
  if (r.has_bias_drift) {
    const Eigen::Vector3d& d = r.bias_drift_nT_per_day;
    const Eigen::Vector3d& s = r.bias_drift_sigma_nT_per_day;
    os << "Bias drift (t0 = " << FormatSignificant(r.bias_drift_reference_time_s, 12) << " s): ("
       << d[0] << " +/- " << s[0] << ", " << d[1] << " +/- " << s[1] << ", " << d[2] << " +/- "
       << s[2] << ") nT/day\n";
  }
}

/// The combinations --vector cannot fit: usage errors (exit 2) naming why.
void CheckVectorFlags(const CalibrateFlags& f, const FitOptions& fit) {
  if (!f.vector) return;
  if (!f.prior.empty() || !f.fix.empty()) {
    throw CLI::ValidationError(
        "--vector", "fits the plain model: no --prior or --fix (held parameters are not "
                    "implemented in the vector refinement)");
  }
  if (!f.bins.empty() || !f.bin_column.empty()) {
    throw CLI::ValidationError(
        "--vector", "fits one model for all samples: drop --bins/--bin-column (a per-bin "
                    "alignment is not implemented)");
  }
  VectorFitOptions vo;
  vo.scalar = fit;
  std::string why;
  if (!vo.IsValid(&why)) throw CLI::ValidationError("--vector", why);
}

/// --drift is an alternative to bins; --drift-t0 belongs to it (usage errors, exit 2).
void CheckDriftFlags(const CalibrateFlags& f, bool binned) {
  if (f.drift && binned) {
    throw CLI::ValidationError("--drift", "is an alternative to --bins/--bin-column: give one");
  }
  if (!f.drift && !std::isnan(f.drift_t0_s)) {
    throw CLI::ValidationError("--drift-t0", "is used by --drift only");
  }
}

void Run(const CalibrateFlags& f) {
  workflow::DatasetOptions opts = f.data.Resolve(/*require_reference=*/true);
  opts.progress = f.progress.Callback();
  FitOptions fit;
  try {
    fit.loss = ParseLossFunction(f.loss);
  } catch (const InputError& e) {
    throw CLI::ValidationError("--loss", e.message());
  }
  fit.loss_scale_nT = f.loss_scale_nT;
  fit.max_iterations = f.max_iterations;
  if (f.threads < 0)
    throw CLI::ValidationError("--threads", "must be 0 (every hardware thread) or more");
  fit.num_threads =
      f.threads > 0 ? f.threads
                    : static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 256u));
  fit.progress = opts.progress;
  ApplyTermFlags(f, &fit);
  fit.reference = opts.reference == workflow::ReferenceSource::kUnknownConstant
                      ? ReferenceMode::kUnknownConstant
                      : ReferenceMode::kGiven;
  std::string level = f.level;
  if (level.empty()) level = opts.aux_columns.empty() ? "constant" : "full";
  const bool all = level == "all";
  if (!all) {
    try {
      fit.level = ParseModelLevel(level);
    } catch (const InputError& e) {
      throw CLI::ValidationError(
          "--level", "'" + level + "': expected bias, bias-scale, constant, full or all");
    }
  } else {
    fit.level = opts.aux_columns.empty() ? ModelLevel::kConstant : ModelLevel::kFull;
  }
  if (fit.level == ModelLevel::kFull && opts.aux_columns.empty()) {
    throw CLI::ValidationError("--level", "full needs telemetry channels (--aux i_px,i_nx,...)");
  }
  std::string why;
  if (!fit.IsValid(&why)) throw CLI::ValidationError("options", why);
  ApplyAttitudeFlags(f, &opts);
  CheckVectorFlags(f, fit);
  const std::optional<BinSpec> bin_spec = BinSpecOf(f, opts, all);
  CheckDriftFlags(f, bin_spec.has_value());
  if (bin_spec && bin_spec->kind == BinKind::kColumn) {
    opts.aux_columns.push_back(f.bin_column);
    if (!opts.aux_units.empty()) opts.aux_units.push_back("");
  }
  if (bin_spec) {
    try {
      ParseParameterGroups(f.per_bin);
    } catch (const InputError& e) {
      throw CLI::ValidationError("--per-bin", e.message());
    }
  }

  const workflow::FixRequest fix = ParseFixFlags(f);
  io::CheckOutputPaths({f.output},
                       {f.input, opts.telemetry_file, opts.tle_file, opts.ref_model, f.prior});
  workflow::LoadedDataset loaded = workflow::LoadDataset(f.input, opts);
  PrintDatasetNotes(loaded);
  const workflow::StagedFitRecord staged = ApplyStagedFlags(f, fix, loaded, &fit);

  std::vector<FitResult> levels;
  std::optional<workflow::CalibrationBins> bins;
  if (bin_spec) {
    bins = FitBinned(f, *bin_spec, fit, &loaded, &levels);
  } else {
    levels = Fit(f, loaded, fit, all);
  }
  workflow::AddPlausibilityDiagnostics(loaded.data, loaded.meta, &levels);
  workflow::CalibrationFile file =
      workflow::MakeCalibrationFile(loaded.meta, std::move(levels), all ? -1 : 0);
  file.meta.staged = staged;
  file.bins = std::move(bins);
  const bool json_to_stdout = f.output == "-";
  std::ostream& human = json_to_stdout ? std::cerr : std::cout;
  human << workflow::FormatCalibrationSummary(file);
  PrintTerms(file.Selected(), human);
  if (file.bins) human << workflow::FormatBinsTable(*file.bins, file.meta.channel_names);
  human.flush();

  const bool usable = SelectBestLevel(file.levels) >= 0;
  if (!usable) {
    const FitResult& r = file.Selected();
    throw CommandFailure("the fit was " + std::string(ToString(r.summary.status)) +
                         (r.HasErrors() ? " with errors (see the diagnostics above)" : "") +
                         (f.output.empty() ? "" : "; nothing written to " + f.output));
  }
  if (!f.output.empty()) {
    workflow::WriteCalibrationJson(file, f.output);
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
