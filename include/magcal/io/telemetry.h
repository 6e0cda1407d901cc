#pragma once
// Telemetry logged at another rate than the magnetometer, merged onto the magnetometer's sample
// times by linear interpolation. Never extrapolated: a sample before the first or after the last
// telemetry time, or inside a gap longer than the maximum gap, gets no value and is dropped.

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

namespace magcal::io {

/// Channels sampled at common, strictly increasing times.
struct TimeSeries {
  std::vector<double> time_s;      ///< M strictly increasing times (s)
  std::vector<std::string> names;  ///< K channel names
  /// The K columns as written in the file ("i_px_A" where "i_px" was asked for): their units.
  std::vector<std::string> columns;
  Eigen::MatrixXd values;          ///< K×M, one column per time
  std::string source;              ///< file name, for messages
  std::string time_column;         ///< the time column's name as written
  std::vector<std::string> warnings;  ///< rows skipped, duplicates dropped, rows sorted
};

/// How a telemetry file is read. Plain struct with documented defaults.
struct TimeSeriesOptions {
  std::string time_column;  ///< "" detects (columns.h)
  /// Unit of the time numbers: "" = from the column name (time_us, TimeUS, ...), else s, ms, us.
  std::string time_units;
  /// UTC of time zero (Unix seconds or ISO 8601); "" = the numbers are already Unix seconds.
  std::string time_offset;
  /// Skip (and report) rows with a bad cell instead of refusing the file.
  bool skip_bad_rows = false;
};

/// Reads `columns` and the time column from a CSV. Rows out of time order are sorted and exact
/// duplicate rows dropped (both reported in `warnings`); rows with a bad cell are refused, or
/// skipped with options.skip_bad_rows. Throws InputError for a missing column, a malformed or
/// non-finite value, two different rows at the same time (naming both lines), or fewer than two
/// usable rows.
TimeSeries ReadTimeSeries(const std::string& path, const std::vector<std::string>& columns,
                          const TimeSeriesOptions& options);
/// As above with the default options and the time column `time_column` ("" = detect).
TimeSeries ReadTimeSeries(const std::string& path, const std::vector<std::string>& columns,
                          const std::string& time_column = {});

struct MergeOptions {
  /// Largest spacing (s) between two telemetry samples that is interpolated across; a sample
  /// time inside a longer gap gets no value. 0 (default) chooses 3 × the median spacing.
  double max_gap_s = 0.0;
  bool IsValid(std::string* why = nullptr) const;
};

struct MergeResult {
  Eigen::MatrixXd values;        ///< K×N interpolated values (NaN where !valid)
  std::vector<bool> valid;       ///< N flags: inside the span and not in a gap
  std::size_t outside_span = 0;  ///< samples before the first or after the last time
  std::size_t in_gap = 0;        ///< samples inside a gap > max gap
  double max_gap_used_s = 0.0;   ///< the max gap that was applied
  std::size_t num_gaps = 0;      ///< telemetry gaps longer than the max gap
};

/// Interpolates `series` at `times_s` (any order). Throws InputError if options are invalid or
/// the series has fewer than two samples.
MergeResult Interpolate(const TimeSeries& series, const Eigen::Ref<const Eigen::VectorXd>& times_s,
                        const MergeOptions& options = {});

/// Streaming use: the value of every channel at one time; false (values untouched) when the time
/// is outside the span or in a gap. `hint` speeds up monotone queries (start at 0).
bool InterpolateAt(const TimeSeries& series, double t_s, double max_gap_s, std::size_t* hint,
                   Eigen::Ref<Eigen::VectorXd> values);

/// The max gap MergeOptions would use for `series` (3 × median spacing when 0 is asked for).
double EffectiveMaxGap(const TimeSeries& series, double max_gap_s);

}  // namespace magcal::io
