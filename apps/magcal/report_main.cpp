// magcal-report: the helper program that `magcal report` hands its command line to, so that only
// this program links Cairo, fontconfig and freetype (the other commands start without them). It
// parses the same flags (report_flags.h) and runs magcal::report::WriteReport.
#include <iostream>
#include <memory>

#include "cli_main.h"
#include "magcal/io/output_paths.h"
#include "magcal/report/report.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_json.h"
#include "magcal/workflow/validate/calibration_reuse.h"
#include "report_flags.h"

namespace magcal::cli {
namespace {

// How to read the data sets: the flags, else what the calibration file recorded (as `validate`).
workflow::DatasetOptions ReadOptions(const ReportFlags& f, const workflow::CalibrationFile& cal) {
  workflow::DatasetOptions opts = f.data.Resolve(/*require_reference=*/false);
  opts.progress = f.progress.Callback();
  std::string why;
  if (!workflow::CompleteFromCalibration(cal.meta, &opts, &why)) {
    throw CLI::ValidationError("--ref-*", why);
  }
  opts.compute_checksum = !cal.meta.input_sha256.empty();  // to recognise the fitted file
  return opts;
}

void Run(const ReportFlags& f) {
  {  // No input may be one of the report's files (with --force it would be replaced).
    std::vector<std::string> outputs;
    for (const std::string& name : report::ReportFileNames())
      outputs.push_back(f.output + "/" + name);
    std::vector<std::string> inputs = f.inputs;
    inputs.insert(inputs.end(), {f.calibration, f.data.telemetry, f.data.tle, f.data.ref_model});
    io::CheckOutputPaths(outputs, inputs);
  }
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  const workflow::DatasetOptions opts = ReadOptions(f, cal);

  report::ReportInput in;
  in.levels = cal.levels;
  in.selected = cal.selected;
  in.title = f.title;
  in.calibration_source = f.calibration;
  in.stated_noise_floor_nT = f.noise_floor_nT;
  if (cal.bins) {
    in.bins = cal.bins->bins;
    in.per_bin_parameters = cal.bins->per_bin_parameters;
    in.bins_by_column = cal.bins->spec.kind == BinKind::kColumn;
  }
  for (const auto& path : f.inputs) {
    workflow::LoadedDataset d = workflow::LoadDataset(path, opts);
    PrintDatasetNotes(d);
    d.data.aux_names = cal.meta.channel_names;  // --aux may name them differently in the files
    if (workflow::IsFittedData(cal.meta, d.meta) && in.fitted_source.empty()) {
      in.fitted_source = d.data.source;
    }
    in.datasets.push_back(std::move(d.data));
  }
  if (f.compare_levels) {
    workflow::LevelComparison c = workflow::CompleteLevels(cal, in.datasets.front());
    in.levels = std::move(c.levels);
    in.selected = c.selected;
    in.notes.insert(in.notes.end(), c.notes.begin(), c.notes.end());
  }

  report::ReportOptions options;
  options.output_dir = f.output;
  options.write_svg = !f.no_svg;
  options.figure_size = {f.width_px, f.height_px};
  options.overwrite = f.force;
  options.progress = opts.progress;
  std::string why;
  if (!options.IsValid(&why)) throw CLI::ValidationError("options", why);

  const report::ReportSummary summary = report::WriteReport(in, options);
  PrintWarnings(summary.warnings);
  for (const auto& file : summary.files) std::cout << file << "\n";
}

}  // namespace
}  // namespace magcal::cli

int main(int argc, char** argv) {
  CLI::App app{"magcal-report: the report command of magcal (run as `magcal report`)"};
  app.require_subcommand(1);
  auto flags = std::make_shared<magcal::cli::ReportFlags>();
  CLI::App* cmd = app.add_subcommand(magcal::cli::kReportCommand, magcal::cli::kReportDescription);
  magcal::cli::RegisterReportFlags(cmd, *flags);
  cmd->callback([flags] { magcal::cli::Run(*flags); });
  return magcal::cli::RunCommandLine(app, argc, argv);
}
