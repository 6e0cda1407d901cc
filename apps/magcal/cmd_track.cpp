// magcal track: the recursive estimator (EKF) over a data set, one sample at a time, estimates
// and 1σ written at a chosen rate.
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/realtime/track.h"
#include "magcal/workflow/calibrate/staged_fit.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_json.h"
#include "magcal/workflow/validate/calibration_reuse.h"

namespace magcal::cli {
namespace {

struct TrackFlags {
  std::string input;
  std::string output = "-";
  std::string prior;
  double rate_hz = 1.0 / 60.0;
  std::string warmup;  // N samples, or "Ns" seconds of data time
  TrackOptions options;
  DatasetFlags data;
};

/// --warmup N (samples) or Ns (seconds of data time) into the options; a usage error otherwise.
void ParseWarmup(const std::string& text, TrackOptions* o) {
  if (text.empty()) return;
  const bool seconds = text.back() == 's';
  const std::string number = seconds ? text.substr(0, text.size() - 1) : text;
  std::size_t used = 0;
  double v = -1.0;
  try {
    v = std::stod(number, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const bool whole = seconds || (v == std::floor(v) && v < 1e15);
  if (used == 0 || used != number.size() || !std::isfinite(v) || v < 0 || !whole) {
    throw CLI::ValidationError("--warmup", "'" + text +
                                               "': expected a number of samples (600) or of "
                                               "seconds of data time (60s)");
  }
  if (seconds) {
    o->warmup_s = v;
  } else {
    o->warmup_samples = static_cast<Eigen::Index>(v);
  }
}

/// The prior calibration mapped to the data's channels by name (S converted between units);
/// a prior channel the data lack is refused, since the filter's state would drop its S.
std::unique_ptr<RecursivePrior> AlignedTrackPrior(const workflow::CalibrationFile& cal,
                                                  const workflow::LoadedDataset& loaded,
                                                  const std::string& path) {
  const workflow::AlignedPrior a =
      workflow::AlignPrior(cal, loaded.data.aux_names, loaded.meta.channel_units, path);
  PrintWarnings(a.warnings);
  if (!a.dropped.empty()) {
    throw InputError("the prior's channel " + a.dropped.front() +
                         " is not among the data's channels: give it with --aux (or a prior "
                         "without it)",
                     path);
  }
  for (const auto& c : a.not_in_prior) {
    std::cerr << "magcal: warning: channel " << c << " is not in " << path
              << ": its S starts at 0 with the default prior variance\n";
  }
  auto prior = std::make_unique<RecursivePrior>();
  prior->model = a.model;
  const FitResult& level = cal.Selected();
  if (level.covariance.rows() == level.model.num_parameters()) {
    prior->covariance = workflow::AlignPriorCovariance(level.covariance, a);
  } else {
    prior->covariance = RecursivePrior::Default(a.model.num_channels()).covariance;
  }
  return prior;
}

void Run(TrackFlags& f) {
  if (!(f.rate_hz >= 0) || !std::isfinite(f.rate_hz)) {
    throw CLI::ValidationError("--rate", "must be a finite number >= 0 (Hz; 0 = every sample)");
  }
  f.options.output_interval_s = f.rate_hz > 0 ? 1.0 / f.rate_hz : 0.0;
  ParseWarmup(f.warmup, &f.options);
  std::string why;
  if (!f.options.IsValid(&why)) throw CLI::ValidationError("options", why);
  workflow::DatasetOptions opts = f.data.Resolve(/*require_reference=*/f.prior.empty());
  io::CheckOutputPaths({f.output},
                       {f.input, f.prior, opts.telemetry_file, opts.tle_file, opts.ref_model});
  std::optional<workflow::CalibrationFile> cal;
  if (!f.prior.empty()) {
    // Read the data as the calibration's were (columns, units, channels, reference), flags win.
    cal = workflow::ReadCalibrationJson(f.prior);
    if (cal->bins) {
      throw InputError("the calibration's parameters change with time (" + cal->bins->Describe() +
                           "): a tracking prior is one constant model; use a calibration "
                           "without --bins",
                       f.prior);
    }
    if (!workflow::CompleteFromCalibration(cal->meta, &opts, &why)) {
      throw CLI::ValidationError("--ref-*", why);
    }
  }
  if (opts.reference == workflow::ReferenceSource::kUnknownConstant) {
    throw CLI::ValidationError("--ref-unknown",
                               "tracking needs a known reference magnitude per sample");
  }
  const workflow::LoadedDataset loaded = workflow::LoadDataset(f.input, opts);
  PrintDatasetNotes(loaded);
  std::unique_ptr<RecursivePrior> prior;
  if (cal) prior = AlignedTrackPrior(*cal, loaded, f.prior);
  io::AtomicOutputFile out(f.output);
  out.Write(TrackCsvHeader(loaded.data.aux_names));
  const TrackSummary s = TrackDataset(loaded.data, prior.get(), f.options,
                                      [&out](const TrackRow& row) { out.Write(TrackCsvRow(row)); });
  if (s.status != TrackStatus::kOk) throw CommandFailure(s.message);
  out.Commit();
  std::cerr << "magcal track: started from " << s.start << "; " << s.message
            << "; mean normalised innovation squared " << s.filter.mean_nis
            << " (about 1 if --noise is right)\n";
  if (s.filter.num_gated > 0) {
    std::cerr << "magcal: warning: " << s.filter.num_gated << " samples gated as outliers\n";
  }
}

}  // namespace

void AddTrackCommand(CLI::App& app) {
  auto f = std::make_shared<TrackFlags>();
  CLI::App* cmd = app.add_subcommand(
      "track",
      "Recursive estimation (extended Kalman filter) of the calibration, sample by "
      "sample; estimates and 1 sigma as CSV");
  cmd->add_option("input", f->input, "data CSV ('-' for stdin)")->required();
  cmd->add_option("-o,--output", f->output, "CSV of estimates (default: stdout)");
  cmd->add_option("--prior", f->prior,
                  "calibration JSON to start from: its selected level and covariance, channels "
                  "by name; the data are read as it records (columns, units, channels, "
                  "reference) unless flags say otherwise (default: a batch fit of the --warmup)");
  cmd->add_option("--prior-inflation", f->options.prior_inflation,
                  "variance multiplier of the prior's covariance (>= 1; default 1)");
  cmd->add_option("--warmup", f->warmup,
                  "without --prior, the batch fit that starts the filter: N samples or Ns "
                  "seconds of data time, e.g. 60s (default 600 samples)");
  cmd->add_option("--rate", f->rate_hz,
                  "output rate of estimates, Hz of data time (default 1/60; 0 = every sample)");
  cmd->add_option("--noise", f->options.filter.sensor_noise_nT,
                  "sensor noise per axis, nT, quantisation included (default 70)");
  cmd->add_option("--ref-noise", f->options.filter.reference_noise_nT,
                  "1 sigma of the reference magnitude itself, nT (default 0)");
  cmd->add_option("--bias-drift", f->options.filter.bias_random_walk_nT_per_sqrt_s,
                  "bias random walk, nT/sqrt(s), to follow a slow drift (default 0)");
  cmd->add_option("--s-drift", f->options.filter.s_random_walk_per_sqrt_s,
                  "S random walk, (nT/unit)/sqrt(s) (default 0)");
  cmd->add_option("--gate", f->options.filter.innovation_gate_sigma,
                  "reject samples whose innovation exceeds this many sigma (default 0: none)");
  f->data.Register(cmd, /*reference=*/true);
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
