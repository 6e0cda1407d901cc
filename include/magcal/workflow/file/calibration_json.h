#pragma once
// The calibration file's JSON codec (docs/json-schema.md); the file's types are in
// calibration_file.h. Written by `magcal calibrate` and `magcal simulate` (the truth), read by
// `apply`, `validate`, the real-time corrector and exports.
//
// Round trip: ReadCalibrationJson(WriteCalibrationJson(f)) reproduces every number bit for bit
// (doubles are written in their shortest round-trip form; non-finite numbers as null -> NaN).

#include <string>
#include <string_view>

#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// The JSON text of a calibration file (2-space indented).
std::string CalibrationToJsonText(const CalibrationFile& file);
/// Parses JSON text; `source` names it in errors. Throws InputError on malformed JSON, a wrong
/// schema, or missing or inconsistent fields (naming the JSON path, e.g. levels[1].sigma).
CalibrationFile CalibrationFromJsonText(std::string_view text, const std::string& source);

/// Writes `file` to `path` atomically (a temporary beside it, renamed on success); "-" writes to
/// stdout. Throws InputError if it cannot be written.
void WriteCalibrationJson(const CalibrationFile& file, const std::string& path);
/// Reads a calibration file ("-" reads stdin). Throws InputError naming the file on any problem.
CalibrationFile ReadCalibrationJson(const std::string& path);

}  // namespace magcal::workflow
