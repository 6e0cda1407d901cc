// The `magcal report` command's work, in a shared module the command loads when it runs, so that
// Cairo, fontconfig and freetype are loaded only when a report is drawn (the other commands start
// without them). The work is magcal::report::WriteReport's.
#include <algorithm>
#include <iostream>

#include "magcal/estimation/calibrate.h"
#include "magcal/report/report.h"
#include "magcal/workflow/calibration_json.h"
#include "magcal/workflow/dataset_reader.h"
#include "report_flags.h"

namespace magcal::cli {
namespace {

// How to read the data sets: the flags, else what the calibration file recorded (as `validate`).
workflow::DatasetOptions ReadOptions(const ReportFlags& f, const workflow::CalibrationFile& cal) {
  workflow::DatasetOptions opts = ResolveForCalibration(f.data, cal.meta);
  opts.compute_checksum = !cal.meta.input_sha256.empty();  // to recognise the fitted file
  return opts;
}

// Fits the levels the file lacks on the first data set (--compare-levels), so figure 1 can show
// the constant calibration beside the time-varying one.
void AddMissingLevels(const workflow::CalibrationFile& cal, const Dataset& first,
                      report::ReportInput* in) {
  ModelLevel top = ModelLevel::kBias;
  for (const FitResult& l : in->levels) top = std::max(top, l.level);
  FitOptions fit;
  fit.level = top;
  fit.reference = cal.Selected().reference;
  const ModelLevel chosen = cal.Selected().level;
  for (FitResult& l : CompareModelLevels(first, fit)) {
    const bool present = std::any_of(in->levels.begin(), in->levels.end(),
                                     [&](const FitResult& r) { return r.level == l.level; });
    if (present) continue;
    in->notes.push_back("The " + std::string(ToString(l.level)) +
                        " level is not in the "
                        "calibration file: the report fitted it on " +
                        first.source + " for comparison (--compare-levels).");
    in->levels.push_back(std::move(l));
  }
  std::sort(in->levels.begin(), in->levels.end(),
            [](const FitResult& a, const FitResult& b) { return a.level < b.level; });
  for (std::size_t i = 0; i < in->levels.size(); ++i) {
    if (in->levels[i].level == chosen) in->selected = static_cast<int>(i);
  }
}

void Run(const ReportFlags& f) {
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  const workflow::DatasetOptions opts = ReadOptions(f, cal);

  report::ReportInput in;
  in.levels = cal.levels;
  in.selected = cal.selected;
  in.title = f.title;
  in.calibration_source = f.calibration;
  in.stated_noise_floor_nT = f.noise_floor_nT;
  for (const auto& path : f.inputs) {
    workflow::LoadedDataset d = workflow::LoadDataset(path, opts);
    PrintDatasetNotes(d);
    d.data.aux_names = cal.meta.channel_names;  // --aux may name them differently in the files
    const bool fitted = !cal.meta.input_sha256.empty()
                            ? d.meta.input_sha256 == cal.meta.input_sha256
                            : d.meta.input_file == cal.meta.input_file;
    if (fitted && in.fitted_source.empty()) in.fitted_source = d.data.source;
    in.datasets.push_back(std::move(d.data));
  }
  if (f.compare_levels) AddMissingLevels(cal, in.datasets.front(), &in);

  report::ReportOptions options;
  options.output_dir = f.output;
  options.write_svg = !f.no_svg;
  options.figure_size = {f.width_px, f.height_px};
  std::string why;
  if (!options.IsValid(&why)) throw CLI::ValidationError("options", why);

  const report::ReportSummary summary = report::WriteReport(in, options);
  PrintWarnings(summary.warnings);
  for (const auto& file : summary.files) std::cout << file << "\n";
}

}  // namespace
}  // namespace magcal::cli

extern "C" __attribute__((visibility("default"))) void magcal_cli_run_report(
    const magcal::cli::ReportFlags& flags) {
  magcal::cli::Run(flags);
}
