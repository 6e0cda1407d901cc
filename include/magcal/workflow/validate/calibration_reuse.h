#pragma once
// Reading more data sets for a calibration that already exists (`magcal validate`, `magcal
// report`): how the fitted file was read, whether a data set is the fitted one, and the model
// levels the file lacks, fitted for comparison.

#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// Completes `options` (what the user gave) with what the calibration's metadata recorded about
/// reading the fitted file (OptionsFromCalibration): the reference (a column, a constant,
/// unknown-constant, or a model with its position columns and units or TLE and satellite) when
/// the options name none, the field unit (columns are detected again), the channels and their
/// units, the time column and unit, the telemetry time column and maximum gap, each where the
/// options are silent (the time offset is never reused: each log has its own). Returns false, with
/// the reason in `why`, when no reference results. Thread-safe (no state).
bool CompleteFromCalibration(const CalibrationMetadata& meta, DatasetOptions* options,
                             std::string* why = nullptr);

/// True if `loaded` (metadata of a data set just read) describes the file `cal` was fitted on:
/// the same SHA-256 if the calibration recorded one, else the same file name.
bool IsFittedData(const CalibrationMetadata& cal, const CalibrationMetadata& loaded);

/// A calibration's levels completed with the levels it lacks.
struct LevelComparison {
  std::vector<FitResult> levels;   ///< the file's levels and the fitted ones, in level order
  int selected = 0;                ///< index of the file's selected level in `levels`
  std::vector<std::string> notes;  ///< one sentence per fitted level, naming the data set
};

/// Fits on `data` every model level up to the file's highest that the file lacks, with the
/// selected level's reference mode, so that a constant calibration can be shown beside a
/// time-varying one. Throws InputError if the file has no levels or the data cannot be fitted.
LevelComparison CompleteLevels(const CalibrationFile& cal, const Dataset& data);

}  // namespace magcal::workflow
