#include "dataset/column_resolution.h"

#include "magcal/io/columns.h"

namespace magcal::workflow::detail {

FieldColumns ResolveFieldColumns(const std::vector<std::string>& header,
                                 const DatasetOptions& options, const std::string& source,
                                 const CalibrationMetadata* recorded) {
  FieldColumns out;
  out.index = io::FindFieldColumns(header, options.field_columns, source);
  bool suffix = false;
  for (int c : out.index) {
    out.names.push_back(header[static_cast<std::size_t>(c)]);
    suffix = suffix || io::UnitFromColumnName(out.names.back()).has_value();
  }
  if (recorded != nullptr && options.units.empty() && !suffix) {
    out.unit = recorded->field_unit;
    out.unit_name = std::string(ToString(out.unit));
    out.scale_to_nT = recorded->field_scale_to_nT;
    return out;
  }
  out.scale_to_nT = ResolveFieldScale(options, out.names, source, &out.unit_name);
  out.unit = io::ParseFieldUnit(out.unit_name);
  return out;
}

ChannelColumns ResolveChannelColumns(const io::CsvReader& reader,
                                     const std::vector<std::string>& names,
                                     bool telemetry_file_given, std::string_view purpose) {
  ChannelColumns out;
  for (const std::string& name : names) {
    const int c = io::FindChannelColumn(reader.header(), name);
    if (c < 0 && !telemetry_file_given) reader.RequireColumn(name, purpose);
    out.here.push_back(c);
    if (c < 0) out.far.push_back(name);
  }
  return out;
}

io::TimeSeriesOptions TelemetryReadOptions(const DatasetOptions& options,
                                           const std::string& telemetry_time_column) {
  io::TimeSeriesOptions to;
  to.time_column = telemetry_time_column;
  to.time_units = options.time_units;
  to.time_offset = options.time_offset;
  to.skip_bad_rows = options.skip_bad_rows;
  return to;
}

}  // namespace magcal::workflow::detail
