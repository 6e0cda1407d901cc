#pragma once
// The calibration file's content (docs/json-schema.md): one or more fitted model levels of one
// data set, with the metadata a user needs to trust and reproduce it: where the data came from,
// how they were read, the reference source, a staged fit's prior. The JSON codec is in
// calibration_json.h; this header holds the types alone.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/core/sensor_model.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/io/units.h"
#include "magcal/workflow/file/calibration_bins.h"

namespace magcal::workflow {

/// Schema identifier written to and required in every file.
inline constexpr std::string_view kCalibrationSchema = "magcal-calibration/1";

/// What a calibration file holds (JSON "kind").
enum class CalibrationKind {
  kCalibration,  ///< "calibration": a fit
  kTruth,        ///< "truth": the model a simulation used
};
inline constexpr CalibrationKind kCalibrationKinds[] = {CalibrationKind::kCalibration,
                                                        CalibrationKind::kTruth};
/// The JSON name of a kind ("calibration", "truth").
std::string_view ToString(CalibrationKind kind);
/// The kind of a JSON name; throws InputError naming `context` and the valid names otherwise.
CalibrationKind ParseCalibrationKind(std::string_view text, const std::string& context = "kind");

/// Where the reference magnitude R comes from: what DatasetOptions asks for and what a
/// calibration file records (JSON "reference.source").
enum class ReferenceSource {
  kNone,             ///< "none": no reference (apply, or data read only for its field)
  kColumn,           ///< "column": a column of the data (DatasetOptions::ref_column)
  kConstant,         ///< "constant": a constant (DatasetOptions::ref_constant_nT)
  kUnknownConstant,  ///< "unknown-constant": constant but unknown; the fit estimates it
  kModel,            ///< "model": a geomagnetic model at each sample's position and time
  kSimulated,        ///< "simulated": a simulation's own field (truth files; never read)
};
inline constexpr ReferenceSource kReferenceSources[] = {
    ReferenceSource::kNone,     ReferenceSource::kColumn,
    ReferenceSource::kConstant, ReferenceSource::kUnknownConstant,
    ReferenceSource::kModel,    ReferenceSource::kSimulated};
/// The JSON name of a reference source ("none", "column", "constant", "unknown-constant",
/// "model", "simulated").
std::string_view ToString(ReferenceSource source);
/// The reference source of a JSON name; throws InputError naming `context` and the valid names.
ReferenceSource ParseReferenceSource(std::string_view text,
                                     const std::string& context = "reference.source");

/// What a staged fit held (`magcal calibrate --prior/--fix`): the prior calibration it started
/// from and the groups and single parameters held. Empty when the fit held nothing.
struct StagedFitRecord {
  std::string prior_file;    ///< the prior calibration file as the user named it ("" = none)
  std::string prior_sha256;  ///< lowercase hex SHA-256 of that file
  std::string prior_level;   ///< the prior's selected level ("full", ...)
  /// Prior channels the data lack (their S was dropped) and data channels the prior lacks (S
  /// taken as 0 where held).
  std::vector<std::string> dropped_prior_channels;
  std::vector<std::string> channels_not_in_prior;
  ParameterGroups hold;               ///< groups held at the prior's (or nominal) values
  std::vector<FixedParameter> fixed;  ///< single parameters held (value empty: the prior's)
  bool Any() const { return !prior_file.empty() || hold.Any() || !fixed.empty(); }
};

/// Where the fitted data came from and how it was read.
struct CalibrationMetadata {
  CalibrationKind kind = CalibrationKind::kCalibration;
  std::string magcal_version;  ///< set by the writer if empty
  std::string created_utc;     ///< ISO 8601 UTC; set by the writer if empty
  std::string input_file;      ///< the data file as the user named it (may be empty)
  std::string input_sha256;    ///< lowercase hex SHA-256 of the data file (may be empty)
  /// The telemetry channels, in the order of the S columns, and their units ("" if unknown).
  std::vector<std::string> channel_names;
  std::vector<std::string> channel_units;
  /// The field columns the data came from (x, y, z), their unit as read (JSON "nT", "uT", "mG",
  /// "G", "counts": io::ToString) and the factor that converted them to nT. Parameters are always
  /// in nT.
  std::vector<std::string> field_columns;
  io::FieldUnit field_unit = io::FieldUnit::kNanotesla;
  double field_scale_to_nT = 1.0;
  /// How the reference magnitude was obtained; `reference_detail` names the column, model or
  /// TLE file.
  ReferenceSource reference_source = ReferenceSource::kColumn;
  std::string reference_detail;
  double reference_constant_nT = 0.0;  ///< the constant, for ReferenceSource::kConstant
  /// How the data were read, so that another data set with the same columns is read the same
  /// way (OptionsFromCalibration). Empty / 0 when not used.
  std::string time_column;  ///< the time column as written
  std::string time_unit;    ///< unit of its numbers: s, ms, us, ns
  std::string time_offset;  ///< --time-offset as given (not reused: each log has its own)
  std::string telemetry_time_column;
  double max_gap_s = 0.0;
  /// A flight log's magnetometer: the topic or message read (sensor_mag, MAG), its instance
  /// (ULog multi id, DataFlash I; -1: the data were not a flight log), and whether ArduPilot's
  /// MAG was kept as logged (the corrections in use applied, not undone): then the calibration
  /// corrects already-corrected data, and an autopilot export of it is refused.
  std::string log_topic;
  int log_instance = -1;
  bool log_as_logged = false;
  std::vector<std::string> position_columns;  ///< the three position columns as written
  std::string position_units;                 ///< "deg,m", "km", ...
  std::string reference_model;                ///< igrf, wmm or a coefficient file
  std::string tle_file;
  std::string tle_satellite;
  /// What the reader did to messy rows: lines skipped for a bad cell, exact duplicates dropped,
  /// rows sorted by time.
  std::vector<std::size_t> skipped_lines;
  std::size_t duplicate_rows_dropped = 0;
  bool rows_sorted = false;
  /// The prior and the held parameters of a staged fit (JSON "staged"; absent when none).
  StagedFitRecord staged;
};

/// A calibration file: the metadata, every fitted level, and which level is the chosen one.
struct CalibrationFile {
  CalibrationMetadata meta;
  std::vector<FitResult> levels;
  int selected = 0;  ///< index into levels of the chosen (best) level
  /// Parameters that change with time (a binned fit): the selected level's model then only
  /// summarises the bins (per-bin values averaged) and readers must use the sample's bin
  /// (CalibrationBins::Find), refusing samples outside every bin. Empty for a constant model.
  std::optional<CalibrationBins> bins;

  /// The chosen level; throws InputError if `levels` is empty or `selected` out of range.
  const FitResult& Selected() const;
  /// The level with the given model level, or nullptr.
  const FitResult* Find(ModelLevel level) const;
};

/// A calibration file for a single known model (e.g. a simulation's truth): level full, zero σ,
/// status converged.
CalibrationFile MakeTruthFile(const SensorModel& model, const std::vector<std::string>& channels,
                              const std::vector<std::string>& channel_units);

}  // namespace magcal::workflow
