#include "magcal/workflow/validate/calibration_reuse.h"

#include <algorithm>

namespace magcal::workflow {

bool CompleteFromCalibration(const CalibrationMetadata& meta, DatasetOptions* options,
                             std::string* why) {
  // Everything the file records (columns, units, channels and their units, time base,
  // telemetry merge, reference with its model, positions or TLE), where the options are silent.
  *options = OptionsFromCalibration(meta, *options);
  if (options->reference == ReferenceSource::kNone) {
    if (why) {
      *why = "the calibration's reference (" + std::string(ToString(meta.reference_source)) +
             ") cannot be reused: give --ref-column, --ref-constant, --ref-unknown or "
             "--ref-model";
    }
    return false;
  }
  return true;
}

bool IsFittedData(const CalibrationMetadata& cal, const CalibrationMetadata& loaded) {
  return !cal.input_sha256.empty() ? loaded.input_sha256 == cal.input_sha256
                                   : loaded.input_file == cal.input_file;
}

LevelComparison CompleteLevels(const CalibrationFile& cal, const Dataset& data) {
  const FitResult& chosen = cal.Selected();  // throws if the file has no levels
  LevelComparison out;
  out.levels = cal.levels;
  ModelLevel top = ModelLevel::kBias;
  for (const FitResult& l : out.levels) top = std::max(top, l.level);
  FitOptions fit;
  fit.level = top;
  fit.reference = chosen.reference;
  const ModelLevel chosen_level = chosen.level;
  for (FitResult& l : CompareModelLevels(data, fit)) {
    const bool present = std::any_of(cal.levels.begin(), cal.levels.end(),
                                     [&](const FitResult& r) { return r.level == l.level; });
    if (present) continue;
    out.notes.push_back("The " + std::string(ToString(l.level)) +
                        " level is not in the calibration file: the report fitted it on " +
                        data.source + " for comparison (--compare-levels).");
    out.levels.push_back(std::move(l));
  }
  std::stable_sort(out.levels.begin(), out.levels.end(),
                   [](const FitResult& a, const FitResult& b) { return a.level < b.level; });
  for (std::size_t i = 0; i < out.levels.size(); ++i) {
    if (out.levels[i].level == chosen_level) out.selected = static_cast<int>(i);
  }
  return out;
}

}  // namespace magcal::workflow
