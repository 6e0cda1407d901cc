#pragma once
// Exporting a calibration for flight code with its channel units right: an autopilot multiplies
// its compensation by battery current in A or by throttle 0..1, so the exported channel's S is
// converted from the unit the calibration recorded (mA, cA, %, ...) to that one, and an export
// whose channel unit is unknown or of the wrong quantity is refused. The exports of a level
// whose coefficients the data could not support (weakly excited channels, unsupported
// parameters) say so.

#include <string>
#include <vector>

#include "magcal/io/flight_log.h"
#include "magcal/realtime/export.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// What to export and how.
struct ExportRequest {
  ExportFormat format = ExportFormat::kJson;
  ExportOptions options;  ///< compensation channel and type, prefix, instance, ...
  /// The compensation channel's unit when the calibration does not record it ("" = refuse an
  /// unknown unit). Must agree with a recorded unit.
  std::string compensation_unit;
  /// The level to export: bias, bias-scale, constant or full; "" = the file's selected level.
  std::string level;
  /// options.instance was given by the user. Otherwise the slot is the calibration's: the flight
  /// log's magnetometer instance it records (and, for PX4, the CAL_MAG<n> whose device id is that
  /// sensor's); a given instance that contradicts it is refused.
  bool instance_given = false;
  /// options.compensation_type was given; otherwise it follows the channel's unit (a current:
  /// current; a fraction 0..1 or %: throttle).
  bool compensation_type_given = false;
};

/// The export job's result: the text, the warnings, and what was exported where.
struct ExportOutcome {
  std::string text;
  std::vector<std::string> warnings;
  std::string level;                 ///< the level exported
  int instance = 0;                  ///< the autopilot slot written
  std::string compensation_channel;  ///< the channel carried as compensation ("" = none)
};

/// The export job (`magcal export`, magcal.export): the level, the autopilot slot, the
/// compensation channel, then ExportLevel. `log` is the flight log the calibration was fitted on
/// (nullptr if none or unknown): PX4 matches calibrations to sensors by device id. Refuses
/// (InputError naming the reason and what to do): a calibration of data kept as logged
/// (--log-as-logged) for an autopilot; a given instance other than the calibration's; a
/// calibration of a flight log's instance > 0 for PX4 when the log cannot tell the slot; several
/// channels with S and none chosen for an autopilot (it carries one).
ExportOutcome RunExport(const CalibrationFile& cal, ExportRequest request,
                        const io::FlightLog* log = nullptr);

/// The exported text of `level` of `cal` and the warnings to show. Throws InputError when the
/// compensation channel's unit is unknown or not a current (current compensation) or a
/// fraction (throttle), or when the level is not usable (its fit failed or was refused).
std::string ExportLevel(const CalibrationFile& cal, const FitResult& level,
                        const ExportRequest& request, std::vector<std::string>* warnings);

}  // namespace magcal::workflow
