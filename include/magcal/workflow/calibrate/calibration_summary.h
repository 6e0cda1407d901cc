#pragma once
// Building a calibration file from fits, choosing its best level, and the summary a person reads.

#include <string>
#include <vector>

#include "magcal/estimation/model_selection.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// A calibration file of `levels` with `meta`; the selected level is `selected` if >= 0, else
/// SelectBestLevel in model_selection.h (or 0 if nothing is usable).
CalibrationFile MakeCalibrationFile(const CalibrationMetadata& meta, std::vector<FitResult> levels,
                                    int selected = -1);

/// The summary `magcal calibrate` prints: data and reference, the selected level's status and
/// parameters ± 1σ (angles in degrees), the accuracy table (RMSE and the angular accuracy at 20 µT
/// and 50 µT for the uncalibrated data and every level), and every diagnostic of every level.
std::string FormatCalibrationSummary(const CalibrationFile& file);

/// The accuracy table alone ("Resulting magnetometer accuracy": RMSE and the angle it subtends at
/// 20 and 50 µT).
std::string FormatAccuracyTable(const CalibrationFile& file);

/// The estimated model terms of `level`, one line each (time shift, temperature scale, bias
/// drift); "" when the level has none.
std::string FormatModelTerms(const FitResult& level);

}  // namespace magcal::workflow
