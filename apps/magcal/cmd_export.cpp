// magcal export: calibration JSON -> parameters for flight code (JSON, C header, PX4, ArduPilot).
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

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
  std::string comp_type;  // "" = from the channel's unit
  bool instance_given = false;
  std::string comp_unit;
  std::string
      log;  // flight log whose CAL_MAG*/COMPASS_* are compared ("" = the calibration's input)
  ExportOptions options;
};

/// The flight log whose parameters are in use: --log, else the calibration's input if it is a
/// log that exists; nullopt for neither.
std::optional<io::FlightLog> InUseLog(const ExportFlags& f,
                                      const workflow::CalibrationMetadata& m) {
  std::string path = f.log;
  if (path.empty()) {
    if (m.input_file.empty() || io::DetectLogFile(m.input_file) == io::LogFormat::kUnknown) {
      return std::nullopt;
    }
    path = m.input_file;
  }
  return io::ReadFlightLog(path);
}

/// PX4 / ArduPilot: the parameters the flight log says are in use beside the exported ones and
/// the change, in the autopilot's units (PX4 gauss, ArduPilot milligauss). On stdout when the
/// export goes to a file, else on stderr.
void PrintInUse(const ExportFlags& f, const io::FlightLog& log, const std::string& text) {
  const auto rows = workflow::CompareWithLog(text, log);
  std::FILE* out = f.output == "-" ? stderr : stdout;
  std::fprintf(out, "in use per %s (values at the start of the log) beside the exported ones:\n",
               log.name.c_str());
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
  workflow::ExportRequest req;
  try {
    req.format = ParseExportFormat(f.format);
    if (!f.comp_type.empty()) f.options.compensation_type = ParseCompensationType(f.comp_type);
    if (!f.level.empty()) ParseModelLevel(f.level);
  } catch (const InputError& e) {
    throw CLI::ValidationError(e.file(), e.message());
  }
  std::string why;
  if (!f.options.IsValid(&why)) throw CLI::ValidationError("options", why);
  const bool autopilot = req.format == ExportFormat::kPx4 || req.format == ExportFormat::kArduPilot;
  if (!f.log.empty() && !autopilot) {
    throw CLI::ValidationError("--log", "only with --format px4 or ardupilot");
  }
  io::CheckOutputPaths({f.output}, {f.calibration, f.log});
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(f.calibration);
  if (f.options.source.empty()) f.options.source = f.calibration;
  req.options = f.options;
  req.compensation_unit = f.comp_unit;
  req.level = f.level;
  req.instance_given = f.instance_given;
  req.compensation_type_given = !f.comp_type.empty();
  const std::optional<io::FlightLog> log = autopilot ? InUseLog(f, cal.meta) : std::nullopt;
  const workflow::ExportOutcome out = workflow::RunExport(cal, req, log ? &*log : nullptr);
  PrintWarnings(out.warnings);
  io::AtomicOutputFile file(f.output);
  file.Write(out.text);
  file.Commit();
  if (log) PrintInUse(f, *log, out.text);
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
                  "default: the slot of the flight log's magnetometer the calibration records, "
                  "else 0")
      ->each([f](const std::string&) { f->instance_given = true; });
  cmd->add_option("--comp-channel", f->options.compensation_channel,
                  "PX4 / ArduPilot: the one channel exported as current or throttle compensation "
                  "(default: the only channel with a fitted S; several: refused unless chosen)");
  cmd->add_option("--comp-type", f->comp_type,
                  "current (the channel must be a current, converted to A) or throttle (a "
                  "fraction 0..1 or %); default: from the channel's unit");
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
