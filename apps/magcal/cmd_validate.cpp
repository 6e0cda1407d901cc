// magcal validate: one calibration applied to several data sets (cross-validation table).
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/output_paths.h"
#include "magcal/workflow/file/calibration_json.h"
#include "magcal/workflow/validate/calibration_reuse.h"
#include "magcal/workflow/validate/cross_validation.h"
#include "progress_display.h"

namespace magcal::cli {
namespace {

struct ValidateFlags {
  std::string calibration;
  std::vector<std::string> inputs;
  std::string output = "-";
  std::string format = "text";
  DatasetFlags data;
  ProgressFlags progress;
  bool refit_per_bin = false;
};

void Run(const ValidateFlags& f) {
  if (f.format != "text" && f.format != "csv") {
    throw CLI::ValidationError("--format", "expected text or csv");
  }
  workflow::DatasetOptions opts = f.data.Resolve(/*require_reference=*/false);
  std::vector<std::string> inputs = f.inputs;
  inputs.insert(inputs.end(), {f.calibration, opts.telemetry_file, opts.tle_file, opts.ref_model});
  io::CheckOutputPaths({f.output}, inputs);
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  opts.progress = f.progress.Callback();
  std::string why;
  if (!workflow::CompleteFromCalibration(cal.meta, &opts, &why)) {
    throw CLI::ValidationError("--ref-*", why);
  }
  opts.compute_checksum = false;
  // A binned calibration by a column: that column is read with the channels and taken out.
  const bool bin_column = cal.bins && cal.bins->spec.kind == BinKind::kColumn;
  if (bin_column) {
    opts.aux_columns.push_back(cal.bins->spec.column);
    if (!opts.aux_units.empty()) opts.aux_units.push_back("");
  }
  if (f.refit_per_bin && !cal.bins) {
    throw CLI::ValidationError("--refit-per-bin", "the calibration has no bins (calibrate --bins)");
  }
  std::vector<Dataset> sets;
  workflow::CrossValidationOptions cv;
  cv.refit_per_bin = f.refit_per_bin;
  std::vector<Eigen::VectorXd>& bin_values = cv.bin_values;
  for (const auto& path : f.inputs) {
    workflow::LoadedDataset d = workflow::LoadDataset(path, opts);
    PrintDatasetNotes(d);
    if (bin_column) bin_values.push_back(workflow::TakeChannel(&d, cal.bins->spec.column));
    d.data.aux_names = cal.meta.channel_names;  // --aux may name them differently in the files
    sets.push_back(std::move(d.data));
  }
  const workflow::CrossValidationTable t = workflow::CrossValidate(cal, sets, cv);
  io::AtomicOutputFile out(f.output);
  out.Write(f.format == "csv" ? t.FormatCsv() : t.Format());
  out.Commit();
}

}  // namespace

void AddValidateCommand(CLI::App& app) {
  auto f = std::make_shared<ValidateFlags>();
  CLI::App* cmd = app.add_subcommand(
      "validate",
      "Apply a calibration to other data sets: the cross-validation table (RMSE of "
      "|B| - R before and after, per model level)");
  cmd->add_option("calibration", f->calibration, "calibration JSON")->required();
  cmd->add_option("inputs", f->inputs, "data CSVs")->required();
  cmd->add_option("-o,--output", f->output, "table file (default: stdout)");
  cmd->add_option("--format", f->format, "text (default) or csv");
  cmd->add_flag("--refit-per-bin", f->refit_per_bin,
                "binned calibration: add the column 'shared-refit', the per-bin groups "
                "refitted on each set with the shared parameters held (validates the shared part "
                "on sets outside the bins)");
  f->data.Register(cmd, /*reference=*/true);
  f->progress.Register(cmd);
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
