#pragma once
// A calibration data set from the CSV files a user has: field columns (detected or named, in
// any supported unit), telemetry channels by name (from the same file or a second CSV at another
// rate, merged by time), and the reference magnitude from a column, a constant, unknown-constant,
// or a geomagnetic model at positions from columns or a TLE.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/progress.h"
#include "magcal/workflow/calibration_json.h"

namespace magcal::workflow {

/// Where the reference magnitude R comes from.
enum class ReferenceSource {
  kNone,             ///< no reference (apply, or data read only for its field)
  kColumn,           ///< a column of the data (DatasetOptions::ref_column)
  kConstant,         ///< a constant (DatasetOptions::ref_constant_nT)
  kUnknownConstant,  ///< constant but unknown: the fit estimates it
  kModel,            ///< a geomagnetic model at each sample's position and time
};

/// What to read and how. Plain struct with documented defaults.
struct DatasetOptions {
  /// Field columns x,y,z; empty detects bx,by,bz / mag_x,... (see columns.h).
  std::vector<std::string> field_columns;
  /// Field unit: "" takes it from the columns' unit suffix (bx_uT), else nT; otherwise one of
  /// nT, uT, mG, G, counts. A suffix that contradicts it is refused.
  std::string units;
  /// nT per count, required (> 0) with units "counts".
  double counts_scale_nT = 0.0;
  /// Refuse a median |B| outside the plausible range (units.h). Turn off for lab data.
  bool check_units = true;
  /// Time column; "" detects unix_s, time_s, time, ... Required by a telemetry merge or a model.
  /// A detected column nothing needs is optional: an unreadable cell drops the times (warning).
  std::string time_column;
  /// Telemetry channels by name, looked up in the data file, then in the telemetry file.
  std::vector<std::string> aux_columns;
  /// Optional second CSV with telemetry at another rate, merged onto the field's times.
  std::string telemetry_file;
  std::string telemetry_time_column;  ///< "" detects, as time_column
  /// Largest telemetry gap interpolated across (s); 0 = 3 × the median telemetry spacing.
  double max_gap_s = 0.0;

  ReferenceSource reference = ReferenceSource::kNone;
  /// The reference column (kColumn); its unit from its suffix (bref_nT), else the field's unit.
  std::string ref_column;
  double ref_constant_nT = 0.0;  ///< kConstant: |B| in nT (> 0)
  /// kModel: "igrf", "wmm" or a coefficient file; positions from `position_columns` or `tle_file`.
  std::string ref_model;
  std::string tle_file;
  /// kModel without a TLE: lat_deg,lon_deg,alt_km (geodetic) or x_km,y_km,z_km (ECEF); empty
  /// detects lat_deg,lon_deg,alt_km then ecef_x_km,ecef_y_km,ecef_z_km then x_km,y_km,z_km.
  std::vector<std::string> position_columns;

  /// Flight logs (PX4 ULog, ArduPilot DataFlash; detected by content, see docs/logs.md): the
  /// magnetometer topic or message; "" = sensor_mag (PX4, raw) or MAG (ArduPilot, with the
  /// offsets in use undone). Telemetry channels (aux_columns) are then "topic.field" or
  /// "topic[instance].field" (e.g. battery_status.current_a, BAT.Curr), or battery_current.
  std::string log_topic;
  /// The magnetometer's instance in the log (ULog multi_id, DataFlash I field; MAG2 is 1).
  int log_instance = 0;
  /// ArduPilot: keep MAG as logged (COMPASS_* offsets, scale, matrix and motor compensation
  /// applied on board) instead of undoing them to get the raw field (default false: undo).
  bool log_as_logged = false;

  /// Compute the SHA-256 of the data file for the calibration's metadata.
  bool compute_checksum = true;
  /// Called as the data file is read (bytes done, of its size if it is a regular file); empty:
  /// none. The library never prints progress itself.
  ProgressCallback progress;

  bool IsValid(std::string* why = nullptr) const;
};

/// The data set and what the calibration file records about how it was read.
struct LoadedDataset {
  Dataset data;                       ///< raw field in nT, aux, time, reference
  CalibrationMetadata meta;           ///< input file, checksum, columns, units, reference
  std::vector<std::string> warnings;  ///< e.g. samples dropped outside the telemetry span
  /// 1-based file line of each sample (for messages about a sample); for a flight log, the
  /// 1-based message number within the magnetometer topic.
  std::vector<std::size_t> lines;
  /// What was read, for the data summary (a flight log: topic, instance, samples, time span,
  /// where the telemetry and the position came from). Empty for CSV.
  std::vector<std::string> notes;
};

/// Reads a data set. Throws InputError naming the file, line and column for malformed input,
/// missing columns, non-finite values, implausible units, an empty file or one without data rows,
/// or a telemetry merge that leaves no sample.
LoadedDataset LoadDataset(const std::string& path, const DatasetOptions& options);

/// The field unit and its nT scale the options and a header determine (see DatasetOptions::units);
/// throws InputError for contradictory units. `unit_name` receives "nT", "uT", ...
double ResolveFieldScale(const DatasetOptions& options, const std::vector<std::string>& field_names,
                         const std::string& source, std::string* unit_name);

}  // namespace magcal::workflow
