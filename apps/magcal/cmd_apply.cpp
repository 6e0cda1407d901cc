// magcal apply: calibration JSON + CSV -> calibrated CSV, streamed in constant memory.
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/output_paths.h"
#include "magcal/workflow/apply/apply.h"
#include "magcal/workflow/file/calibration_json.h"
#include "progress_display.h"

namespace magcal::cli {
namespace {

struct ApplyFlags {
  std::string calibration;
  std::string input = "-";
  std::string output = "-";
  workflow::ApplyOptions opts;
  std::string field_columns, aux;
  bool no_unit_check = false;
  ProgressFlags progress;
};

// Read block of apply (4 MiB): two are held (one read while the other is corrected) with about one
// block of output, so memory stays at a few blocks whatever the input's length.
constexpr std::size_t kApplyBlockBytes = std::size_t{4} << 20;

void Run(ApplyFlags& f) {
  f.opts.field_columns = SplitList(f.field_columns);
  f.opts.aux_columns = SplitList(f.aux);
  f.opts.check_units = !f.no_unit_check;
  f.opts.progress = f.progress.Callback();
  std::string why;
  if (!f.opts.IsValid(&why)) throw CLI::ValidationError("options", why);
  io::CheckOutputPaths({f.output}, {f.calibration, f.input, f.opts.telemetry_file});
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  io::CsvOptions csv;
  csv.buffer_bytes = kApplyBlockBytes;
  io::CsvReader in(f.input, csv);
  io::AtomicOutputFile out(f.output);
  const workflow::ApplySummary s = workflow::ApplyCalibration(cal, in, out, f.opts);
  out.Commit();
  PrintWarnings(s.warnings);
}

}  // namespace

void AddApplyCommand(CLI::App& app) {
  auto f = std::make_shared<ApplyFlags>();
  CLI::App* cmd = app.add_subcommand(
      "apply",
      "Apply a calibration to a CSV: every column kept, bx_cal_nT,by_cal_nT,bz_cal_nT,"
      "b_cal_nT appended (streams stdin to stdout)");
  cmd->add_option("calibration", f->calibration, "calibration JSON")->required();
  cmd->add_option("input", f->input, "data CSV (default '-': stdin)");
  cmd->add_option("-o,--output", f->output, "calibrated CSV (default: stdout)");
  cmd->add_option("--level", f->opts.level,
                  "level to apply: bias, bias-scale, constant, full (default: the selected one; "
                  "a level without S needs no channels)");
  cmd->add_option("--field-columns", f->field_columns, "field columns x,y,z (default: detect)");
  cmd->add_option("--units", f->opts.units,
                  "field unit (default: the columns' suffix, else the calibration's)");
  cmd->add_option("--counts-scale", f->opts.counts_scale_nT, "nT per count, with --units counts");
  cmd->add_option(
      "--aux", f->aux,
      "the CSV columns of the calibration's channels, in its order (default: its names)");
  cmd->add_option("--telemetry", f->opts.telemetry_file,
                  "CSV with channels the data lacks, merged by time (held in memory)");
  cmd->add_option("--time-column", f->opts.time_column, "time column (default: detect)");
  cmd->add_option("--telemetry-time-column", f->opts.telemetry_time_column,
                  "telemetry time column (default: detect)");
  cmd->add_option("--time-units", f->opts.time_units,
                  "unit of numeric times: s, ms, us, ns (default: from the column names)");
  cmd->add_option("--time-offset", f->opts.time_offset,
                  "UTC of time zero of relative times (ISO 8601 or Unix s), both files");
  cmd->add_option("--max-gap", f->opts.max_gap_s,
                  "largest telemetry gap interpolated across, s (0: 3 x median spacing)");
  cmd->add_flag("--no-unit-check", f->no_unit_check,
                "accept a median |B| (first 1000 rows) outside 1000..500000 nT");
  cmd->add_option("--decimals", f->opts.decimals, "digits after the point of the output, nT (3)");
  cmd->add_option("--threads", f->opts.threads,
                  "threads correcting the rows (0: every hardware thread, the default; 1: row by "
                  "row); the output is the same");
  f->progress.Register(cmd);
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
