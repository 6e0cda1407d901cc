// magcal export: calibration JSON -> parameters for flight code (JSON, C header, PX4, ArduPilot).
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/flight_log.h"
#include "magcal/io/output_paths.h"
#include "magcal/realtime/export.h"
#include "magcal/workflow/dataset/log_dataset.h"
#include "magcal/workflow/export/export_calibration.h"
#include "magcal/workflow/file/calibration_json.h"

namespace magcal::cli {
namespace {

struct ExportFlags {
  std::string calibration;
  std::string output = "-";
  std::string format = "json";
  std::string level;
  std::string comp_type = "current";
  std::string comp_unit;
  std::string
      log;  // flight log whose CAL_MAG*/COMPASS_* are compared ("" = the calibration's input)
  ExportOptions options;
};

/// PX4 / ArduPilot: the parameters the flight log says are in use beside the exported ones and
/// the change, in the autopilot's units (PX4 gauss, ArduPilot milligauss). On stdout when the
/// export goes to a file, else on stderr.
void CompareWithLogParameters(const ExportFlags& f, const workflow::CalibrationMetadata& meta,
                              const std::string& text) {
  const std::string& input_file = meta.input_file;
  std::string path = f.log;
  if (path.empty()) {
    if (input_file.empty() || io::DetectLogFile(input_file) == io::LogFormat::kUnknown) return;
    path = input_file;
  }
  const io::FlightLog log = io::ReadFlightLog(path);
  const auto rows = workflow::CompareWithLog(text, log);
  std::FILE* out = f.output == "-" ? stderr : stdout;
  if (log.format == io::LogFormat::kULog && !meta.field_columns.empty()) {
    const int slot = workflow::Px4CalibrationSlot(log, meta.field_columns[0]);
    if (slot >= 0 && slot != f.options.instance) {
      std::fprintf(stderr,
                   "magcal: warning: the log calibrates this sensor (%s) in CAL_MAG%d (its "
                   "CAL_MAG%d_ID is the sensor's device_id), not CAL_MAG%d: export with "
                   "--instance %d\n",
                   meta.field_columns[0].c_str(), slot, slot, f.options.instance, slot);
    }
  }
  std::fprintf(out, "in use per %s (values at the start of the log) beside the exported ones:\n",
               path.c_str());
  std::fprintf(out, "  %-20s %14s %14s %14s\n", "parameter", "in use", "exported", "change");
  for (const auto& r : rows) {
    if (r.in_log) {
      std::fprintf(out, "  %-20s %14.6g %14.6g %+14.6g\n", r.name.c_str(), r.in_use, r.exported,
                   r.exported - r.in_use);
    } else {
      std::fprintf(out, "  %-20s %14s %14.6g %14s\n", r.name.c_str(), "(not in log)", r.exported,
                   "");
    }
  }
}

void Run(ExportFlags& f) {
  ExportFormat format;
  try {
    format = ParseExportFormat(f.format);
    f.options.compensation_type = ParseCompensationType(f.comp_type);
  } catch (const InputError& e) {
    throw CLI::ValidationError(e.file(), e.message());
  }
  std::string why;
  if (!f.options.IsValid(&why)) throw CLI::ValidationError("options", why);
  if (!f.log.empty() && format != ExportFormat::kPx4 && format != ExportFormat::kArduPilot) {
    throw CLI::ValidationError("--log", "only with --format px4 or ardupilot");
  }
  io::CheckOutputPaths({f.output}, {f.calibration, f.log});
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  const FitResult* level = &cal.Selected();
  if (!f.level.empty()) {
    level = nullptr;
    try {
      level = cal.Find(ParseModelLevel(f.level));
    } catch (const InputError& e) {
      throw CLI::ValidationError("--level", e.message());
    }
    if (!level) throw InputError("the calibration has no level '" + f.level + "'", f.calibration);
  }
  if (f.options.source.empty()) f.options.source = f.calibration;
  workflow::ExportRequest req;
  req.format = format;
  req.options = f.options;
  req.compensation_unit = f.comp_unit;
  std::vector<std::string> warnings;
  const std::string text = workflow::ExportLevel(cal, *level, req, &warnings);
  PrintWarnings(warnings);
  io::AtomicOutputFile out(f.output);
  out.Write(text);
  out.Commit();
  if (format == ExportFormat::kPx4 || format == ExportFormat::kArduPilot) {
    CompareWithLogParameters(f, cal.meta, text);
  }
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto f = std::make_shared<ExportFlags>();
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Write a calibration's parameters for flight code: JSON, a C header, or PX4 / "
      "ArduPilot parameter files");
  cmd->add_option("calibration", f->calibration, "calibration JSON")->required();
  cmd->add_option("--format", f->format, "json (default), c-header, px4 or ardupilot");
  cmd->add_option("-o,--output", f->output, "file to write (default: stdout)");
  cmd->add_option("--level", f->level,
                  "level to export: bias, bias-scale, constant, full (default: the selected one)");
  cmd->add_option("--prefix", f->options.symbol_prefix,
                  "C header: prefix of every identifier (default magcal_cal)");
  cmd->add_option("--instance", f->options.instance,
                  "PX4 CAL_MAG<n> (0..3) / ArduPilot compass 0..2 (COMPASS_OFS, OFS2, OFS3); "
                  "default 0");
  cmd->add_option("--comp-channel", f->options.compensation_channel,
                  "PX4 / ArduPilot: the one channel exported as current or throttle compensation "
                  "(default: none)");
  cmd->add_option("--comp-type", f->comp_type,
                  "current (default; the channel must be a current, converted to A) or "
                  "throttle (the channel must be a fraction 0..1 or %)");
  cmd->add_option("--comp-unit", f->comp_unit,
                  "unit of the --comp-channel when the calibration does not record it (A, mA, "
                  "cA; 1 or % for throttle); S is converted to per A (or per unit throttle)");
  cmd->add_option("--px4-battery", f->options.px4_battery_instance,
                  "PX4: battery_status instance of the current, 0 or 1 (CAL_MAG_COMP_TYP 2 or 3)");
  cmd->add_option("--log", f->log,
                  "PX4 / ArduPilot: flight log whose CAL_MAG* / COMPASS_* parameters are printed "
                  "beside the exported values (default: the calibration's input, if a log)");
  cmd->callback([f] { Run(*f); });
}

}  // namespace magcal::cli
