#pragma once
// A calibration data set from the CSV files a user has: field columns (detected or named, in
// any supported unit), telemetry channels by name and unit (from the same file or a second CSV
// at another rate, merged by time), and the reference magnitude from a column, a constant,
// unknown-constant, or a geomagnetic model at positions from columns or a TLE. Real telemetry is
// messy: rows out of time order are sorted, exact duplicates dropped, and rows with a bad cell
// skipped on request (each reported).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/progress.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/io/line_numbers.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// What to read and how. Plain struct with documented defaults.
struct DatasetOptions {
  /// Field columns x,y,z; empty detects bx,by,bz / mag_x,... (see columns.h).
  std::vector<std::string> field_columns;
  /// Field unit: "" takes it from the columns' unit (bx_uT, "MAG_X [uT]"), else nT; otherwise
  /// one of nT, uT, mG, G, counts. A name that contradicts it is refused.
  std::string units;
  /// nT per count, required (> 0) with units "counts".
  double counts_scale_nT = 0.0;
  /// Refuse a median |B| outside the plausible range (units.h). Turn off for lab data.
  bool check_units = true;
  /// Time column; "" detects unix_s, time_s, time, TimeUS, ... Required by a telemetry merge or
  /// a model. A detected column nothing needs is optional: an unreadable cell drops the times.
  std::string time_column;
  /// Unit of the time column's numbers: "" = from its name (time_us, TimeUS, time_ms, ...;
  /// none: seconds), else s, ms, us, ns. Applies to the telemetry file's time column too.
  std::string time_units;
  /// UTC of time zero of numeric times (Unix seconds or ISO 8601); "" = the numbers are UTC
  /// Unix seconds already. A field model refuses relative (boot) times without it.
  std::string time_offset;
  /// Telemetry channels by name, looked up in the data file, then in the telemetry file.
  std::vector<std::string> aux_columns;
  /// Units of the channels (as many as aux_columns, or empty): "" = from the column name
  /// (i_bat_A, "current [mA]", "temp (degC)"); else A, mA, V, degC, %, 1, ... A name that
  /// contradicts the unit is refused; a channel without a unit is recorded as unknown ("").
  std::vector<std::string> aux_units;
  /// Optional second CSV with telemetry at another rate, merged onto the field's times.
  std::string telemetry_file;
  std::string telemetry_time_column;  ///< "" detects, as time_column
  /// Largest telemetry gap interpolated across (s); 0 = 3 × the median telemetry spacing.
  double max_gap_s = 0.0;
  /// A row with an empty, malformed or non-finite cell in a column that is read: false
  /// (default) refuses the file naming the line and column; true skips the row, and the
  /// skipped lines are reported (warnings, and the calibration file).
  bool skip_bad_rows = false;

  ReferenceSource reference = ReferenceSource::kNone;
  /// The reference column (kColumn); its unit from its name (bref_nT), else the field's unit.
  std::string ref_column;
  double ref_constant_nT = 0.0;  ///< kConstant: |B| in nT (> 0)
  /// kModel: "igrf", "wmm" or a coefficient file; positions from `position_columns` or `tle_file`.
  std::string ref_model;
  std::string tle_file;
  /// The satellite of a multi-satellite TLE file: name or catalogue number ("" = the only one).
  std::string tle_satellite;
  /// Refuse a TLE whose epoch is more than this many days from a sample (0 = never refuse); a
  /// warning beyond 3 days.
  double tle_max_age_days = 14.0;
  /// kModel without a TLE: latitude, longitude, height or ECEF x, y, z (see FindPositionColumns);
  /// empty detects lat,lon,alt (any unit suffix), ecef_x,ecef_y,ecef_z, x_km,y_km,z_km.
  std::vector<std::string> position_columns;
  /// Units of the positions: "" from the names; else "deg,m", "m", "km", "rad,ft", "degE7,mm".
  std::string position_units;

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

  /// Attitude quaternion columns for the attitude-aided vector calibration: four names in the
  /// file's order (w,x,y,z for scalar-first, x,y,z,w for scalar-last), read from the data CSV
  /// (never interpolated from a telemetry file); for a flight log "topic.field" names of one
  /// topic (PX4: vehicle_attitude.q[0],...,q[3]), interpolated onto the magnetometer's times.
  /// Empty: no attitude. Needs a field model reference (kModel), whose vectors are computed in
  /// `attitude_frame`.
  std::vector<std::string> attitude_columns;
  /// How the quaternions are written (core/attitude.h): "" = "scalar-first,body-to-ref,hamilton"
  /// (PX4 vehicle_attitude.q: body FRD to NED).
  std::string attitude_convention;
  /// The frame the attitude rotates the body into: "ned" (default), "ecef" or "teme".
  std::string attitude_frame = "ned";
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
  io::LineNumbers lines;
  /// What was read, for the data summary (a flight log: topic, instance, samples, time span,
  /// where the telemetry and the position came from). Empty for CSV.
  std::vector<std::string> notes;
  /// The attitude (q_ref_from_body) and the model's reference vectors in its frame, one per
  /// sample; empty (size 0) without DatasetOptions::attitude_columns.
  AttitudeReference attitude;
};

/// Reads a data set. Throws InputError naming the file, line and column for malformed input,
/// missing columns, non-finite values, implausible units, positions or dates, an empty file or
/// one without data rows, two different rows at the same time, or a telemetry merge that leaves
/// no sample.
LoadedDataset LoadDataset(const std::string& path, const DatasetOptions& options);

/// The plausibility of the reference's unit (DatasetOptions::check_units): a constant (nT) or the
/// median of a reference column outside the range of the Earth's field (units.h) is refused
/// (InputError naming `source` and what to do). Every reader of a data set runs it: CSV, flight
/// logs, and the calibrate job on samples given in memory.
void CheckReferenceUnit(const DatasetOptions& options, const DatasetView& data,
                        const std::string& source);
/// As above with the reference column's typical magnitude given (nT): the median of the
/// samples, or the RMS through partial sums.
void CheckReferenceUnit(const DatasetOptions& options, double typical_nT,
                        const std::string& source);

/// The options a calibration file records about how its data were read (columns, units,
/// channels and their units, time base, telemetry merge, reference), for reading another data
/// set the same way; `flags` given explicitly (non-empty / non-default) win.
DatasetOptions OptionsFromCalibration(const CalibrationMetadata& meta, const DatasetOptions& flags);

/// The field unit and its nT scale the options and a header determine (see DatasetOptions::units);
/// throws InputError for contradictory units. `unit_name` receives "nT", "uT", ...
double ResolveFieldScale(const DatasetOptions& options, const std::vector<std::string>& field_names,
                         const std::string& source, std::string* unit_name);

}  // namespace magcal::workflow
