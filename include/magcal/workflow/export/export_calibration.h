#pragma once
// Exporting a calibration for flight code with its channel units right: an autopilot multiplies
// its compensation by battery current in A or by throttle 0..1, so the exported channel's S is
// converted from the unit the calibration recorded (mA, cA, %, ...) to that one, and an export
// whose channel unit is unknown or of the wrong quantity is refused. The exports of a level
// whose coefficients the data could not support (weakly excited channels, unsupported
// parameters) say so.

#include <string>
#include <vector>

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
};

/// The exported text of `level` of `cal` and the warnings to show. Throws InputError when the
/// compensation channel's unit is unknown or not a current (current compensation) or a
/// fraction (throttle), or when the level is not usable (its fit failed or was refused).
std::string ExportLevel(const CalibrationFile& cal, const FitResult& level,
                        const ExportRequest& request, std::vector<std::string>* warnings);

}  // namespace magcal::workflow
