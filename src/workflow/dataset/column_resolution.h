#pragma once
// The columns a CSV data file is read from, resolved one way for LoadDataset (dataset_reader.cpp)
// and ApplyCalibration (apply.cpp): the three field columns and their unit, each telemetry
// channel in this file or in the telemetry file, and the telemetry file's reading options.
// Internal to magcal_workflow.

#include <array>
#include <string>
#include <vector>

#include "magcal/io/csv_reader.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/units.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow::detail {

/// The field columns of a header and the unit their numbers are in.
struct FieldColumns {
  std::array<int, 3> index{-1, -1, -1};  ///< header indices of x, y, z
  std::vector<std::string> names;        ///< the three column names as written
  io::FieldUnit unit = io::FieldUnit::kNanotesla;
  std::string unit_name = "nT";  ///< ToString(unit), as CalibrationMetadata records it
  double scale_to_nT = 1.0;      ///< nT per unit of the file's numbers
};

/// The field columns `options.field_columns` names (or detected), with their unit from
/// options.units / options.counts_scale_nT or the names' suffixes (ResolveFieldScale). With
/// `recorded` (a calibration's metadata) and neither a unit option nor a suffix, the unit and
/// scale recorded there. Throws InputError naming `source` for missing columns or contradictory
/// units.
FieldColumns ResolveFieldColumns(const std::vector<std::string>& header,
                                 const DatasetOptions& options, const std::string& source,
                                 const CalibrationMetadata* recorded = nullptr);

/// Where each telemetry channel is read: a column of this file (`here[k]` >= 0), else the
/// telemetry file (`here[k]` = -1, its name in `far`, in channel order).
struct ChannelColumns {
  std::vector<int> here;
  std::vector<std::string> far;
};

/// The channel columns of `names` in `reader`'s header ("i_px" finds "i_px_A"). Without a
/// telemetry file (`telemetry_file_given` false) a channel missing from the header throws
/// InputError (RequireColumn, with `purpose`).
ChannelColumns ResolveChannelColumns(const io::CsvReader& reader,
                                     const std::vector<std::string>& names,
                                     bool telemetry_file_given, std::string_view purpose);

/// How the telemetry file is read: its time column (`telemetry_time_column`, detected if empty)
/// and the time unit, offset and bad-row rule of the data options.
io::TimeSeriesOptions TelemetryReadOptions(const DatasetOptions& options,
                                           const std::string& telemetry_time_column);

}  // namespace magcal::workflow::detail
