// magcal track: the recursive estimator (EKF) over a data set, one sample at a time, estimates
// and 1σ written at a chosen rate.
#include <cmath>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/realtime/track.h"
#include "magcal/workflow/calibration_json.h"
#include "magcal/workflow/dataset_reader.h"

namespace magcal::cli {
namespace {

struct TrackFlags {
  std::string input;
  std::string output = "-";
  std::string prior;
  double rate_hz = 1.0 / 60.0;
  TrackOptions options;
  DatasetFlags data;
};

void Run(TrackFlags& f) {
  if (!(f.rate_hz >= 0) || !std::isfinite(f.rate_hz)) {
    throw CLI::ValidationError("--rate", "must be a finite number >= 0 (Hz; 0 = every sample)");
  }
  f.options.output_interval_s = f.rate_hz > 0 ? 1.0 / f.rate_hz : 0.0;
  std::string why;
  if (!f.options.IsValid(&why)) throw CLI::ValidationError("options", why);
  const workflow::DatasetOptions opts = f.data.Resolve(/*require_reference=*/true);
  if (opts.reference == workflow::ReferenceSource::kUnknownConstant) {
    throw CLI::ValidationError("--ref-unknown",
                               "tracking needs a known reference magnitude per sample");
  }
  io::CheckOutputPaths({f.output}, {f.input, f.prior, opts.telemetry_file, opts.tle_file,
                                   opts.ref_model});
  std::unique_ptr<RecursivePrior> prior;
  if (!f.prior.empty()) {
    const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.prior);
    if (cal.bins) {
      throw InputError("the calibration's parameters change with time (" + cal.bins->Describe() +
                           "): a tracking prior is one constant model; use a calibration "
                           "without --bins",
                       f.prior);
    }
    const FitResult& level = cal.Selected();
    prior = std::make_unique<RecursivePrior>();
    prior->model = level.model;
    prior->covariance = level.covariance;
    if (prior->covariance.rows() != level.model.num_parameters()) {
      prior->covariance = RecursivePrior::Default(level.model.num_channels()).covariance;
    }
  }
  const workflow::LoadedDataset loaded = workflow::LoadDataset(f.input, opts);
  PrintDatasetNotes(loaded);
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
                  "calibration JSON to start from (default: a batch fit of the first "
                  "--warmup samples)");
  cmd->add_option("--prior-inflation", f->options.prior_inflation,
                  "variance multiplier of the prior's covariance (>= 1; default 1)");
  cmd->add_option("--warmup", f->options.warmup_samples,
                  "samples fitted in batch to start the filter without --prior (default 600)");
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
