// magcal validate: one calibration applied to several data sets (cross-validation table).
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/io/atomic_file.h"
#include "magcal/workflow/calibration_json.h"
#include "magcal/workflow/cross_validation.h"

namespace magcal::cli {
namespace {

struct ValidateFlags {
  std::string calibration;
  std::vector<std::string> inputs;
  std::string output = "-";
  std::string format = "text";
  DatasetFlags data;
};

void Run(const ValidateFlags& f) {
  if (f.format != "text" && f.format != "csv") {
    throw CLI::ValidationError("--format", "expected text or csv");
  }
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  workflow::DatasetOptions opts = f.data.Resolve(/*require_reference=*/false);
  if (opts.reference == workflow::ReferenceSource::kNone) {
    // Without a reference flag, use the calibration's own reference column if it had one.
    if (cal.meta.reference_source == "column" && !cal.meta.reference_detail.empty()) {
      opts.reference = workflow::ReferenceSource::kColumn;
      opts.ref_column = cal.meta.reference_detail;
    } else if (cal.meta.reference_source == "constant") {
      opts.reference = workflow::ReferenceSource::kConstant;
      opts.ref_constant_nT = cal.meta.reference_constant_nT;
    } else if (cal.meta.reference_source == "unknown-constant") {
      opts.reference = workflow::ReferenceSource::kUnknownConstant;
    } else {
      throw CLI::ValidationError("--ref-*", "the calibration's reference (" +
                                                cal.meta.reference_source +
                                                ") cannot be reused: give --ref-column, "
                                                "--ref-constant, --ref-unknown or --ref-model");
    }
  }
  if (opts.aux_columns.empty()) opts.aux_columns = cal.meta.channel_names;
  if (opts.field_columns.empty() && opts.units.empty() && cal.meta.field_unit != "nT") {
    opts.units = cal.meta.field_unit;
    opts.counts_scale_nT = cal.meta.field_unit == "counts" ? cal.meta.field_scale_to_nT : 0.0;
  }
  opts.compute_checksum = false;
  std::vector<Dataset> sets;
  for (const auto& path : f.inputs) {
    workflow::LoadedDataset d = workflow::LoadDataset(path, opts);
    PrintDatasetNotes(d);
    d.data.aux_names = cal.meta.channel_names;  // --aux may name them differently in the files
    sets.push_back(std::move(d.data));
  }
  const workflow::CrossValidationTable t = workflow::CrossValidate(cal, sets);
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
  f->data.Register(cmd, /*reference=*/true);
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
