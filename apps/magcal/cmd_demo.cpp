// magcal demo: the main job on the embedded default. Simulates a RAX-like pass, calibrates it
// at every model level, prints the before/after table. Writes nothing unless -o DIR is given.
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/calibrate/calibrate_job.h"
#include "magcal/workflow/calibrate/calibration_summary.h"
#include "magcal/workflow/file/calibration_json.h"
#include "magcal/workflow/simulate/simulated_csv.h"

namespace magcal::cli {
namespace {

struct DemoFlags {
  std::string output_dir;
  std::uint64_t seed = 1;
};

void Run(const DemoFlags& f) {
  sim::PassConfig config;
  config.seed = f.seed;
  const sim::SimulatedPass pass = sim::SimulatePass(config);
  std::cout << "magcal demo: a simulated RAX-like pass (" << pass.data.size() << " samples at "
            << config.rate_hz << " Hz; SGP4 orbit from a RAX-like TLE through "
            << config.field_model << "; tumbling; four panel currents with eclipse;"
            << " noise floor " << pass.noise_floor_nT << " nT per axis), seed " << config.seed
            << "\n"
            << "Calibrated from |B| alone against the simulated reference magnitude.\n\n";

  workflow::LoadedDataset loaded;
  loaded.data = pass.data;
  workflow::CalibrationMetadata& meta = loaded.meta;
  meta.input_file = f.output_dir.empty() ? "<simulated>" : f.output_dir + "/pass.csv";
  meta.channel_names = pass.data.aux_names;
  meta.channel_units.assign(meta.channel_names.size(), "A");
  meta.field_columns = {"bx_nT", "by_nT", "bz_nT"};
  meta.reference_source = workflow::ReferenceSource::kColumn;
  meta.reference_detail = "bref_nT";
  workflow::CalibrateRequest request;  // every level up to full, compared; one thread
  request.level = workflow::kAllLevels;
  request.data.reference = workflow::ReferenceSource::kColumn;
  request.data.ref_column = "bref_nT";
  request.fit.num_threads = 1;
  const std::vector<std::string> channel_units = meta.channel_units;
  const std::vector<std::string> field_columns = meta.field_columns;
  const workflow::CalibrateOutcome outcome = workflow::RunCalibrate(request, std::move(loaded));
  const workflow::CalibrationFile& file = outcome.file;
  std::cout << workflow::FormatAccuracyTable(file) << "\n";

  // Truth against the selected fit, for the reader to judge.
  const FitResult& best = file.Selected();
  const Eigen::VectorXd p = best.model.Pack(), t = pass.truth.Pack();
  std::cout << "Selected level '" << ToString(best.level) << "' against the simulation's truth:\n";
  const auto names = SensorModel::ParameterNames(pass.data.aux_names);
  char buf[200];
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    std::snprintf(
        buf, sizeof buf, "  %-16s fit %14.6g  truth %14.6g  (fit - truth)/sigma %6.2f\n",
        names[static_cast<std::size_t>(i)].c_str(), p[i], t[i],
        best.sigma.size() == p.size() && best.sigma[i] > 0 ? (p[i] - t[i]) / best.sigma[i] : 0.0);
    std::cout << buf;
  }
  for (const auto& l : file.levels) {
    for (const auto& d : l.diagnostics) {
      std::cout << "  [" << ToString(l.level) << "] " << ToString(d.severity) << " " << d.code
                << ": " << d.message << "\n";
    }
  }

  if (!f.output_dir.empty()) {
    const bool created = ::mkdir(f.output_dir.c_str(), 0777) == 0;
    if (!created && errno != EEXIST) {
      throw InputError(std::string("cannot create the directory: ") + std::strerror(errno),
                       f.output_dir);
    }
    try {  // all three files or none, and no directory left behind on failure
      io::AtomicOutputFile csv(f.output_dir + "/pass.csv");
      workflow::WriteSimulatedCsv(pass, csv);
      workflow::CalibrationFile truth =
          workflow::MakeTruthFile(pass.truth, pass.data.aux_names, channel_units);
      truth.meta.field_columns = field_columns;
      io::AtomicOutputFile tj(f.output_dir + "/truth.json");
      tj.Write(workflow::CalibrationToJsonText(truth));
      io::AtomicOutputFile cj(f.output_dir + "/calibration.json");
      cj.Write(workflow::CalibrationToJsonText(file));
      io::CommitAll({&csv, &tj, &cj});
    } catch (...) {
      if (created) ::rmdir(f.output_dir.c_str());
      throw;
    }
    std::cout << "\nWrote " << f.output_dir << "/pass.csv, truth.json, calibration.json\n";
  }
  if (!outcome.usable) throw CommandFailure("no model level gave a usable fit: " + outcome.refusal);
}

}  // namespace

void AddDemoCommand(CLI::App& app) {
  auto f = std::make_shared<DemoFlags>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Simulate a RAX-like pass, calibrate it at every model level, print the table");
  cmd->add_option("-o,--output-dir", f->output_dir,
                  "also write pass.csv, truth.json and calibration.json here");
  cmd->add_option("--seed", f->seed, "random seed (default 1)");
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
