# Bytes <-> tables: CSV reading and writing, units, column names, telemetry merge by time, atomic
# output files, SHA-256, PX4 ULog and ArduPilot DataFlash flight logs. Depends on core only.
add_library(magcal_io
  csv_reader.cpp
  line_numbers.cpp
  csv_cells.cpp
  csv_columns.cpp
  csv_line_blocks.cpp
  csv_row_cursor.cpp
  csv_writer.cpp
  fixed_number.cpp
  units.cpp
  columns.cpp
  telemetry.cpp
  atomic_file.cpp
  sha256.cpp
  async_sha256.cpp
  time_column.cpp
  row_order.cpp
  flight_log.cpp
  ulog.cpp
  dataflash.cpp
  bounded_json.cpp
  output_paths.cpp)
add_library(magcal::io ALIAS magcal_io)
# bounded_json.h parses JSON for the workflow's readers (nlohmann::json in its interface).
target_link_libraries(magcal_io PUBLIC magcal_core nlohmann_json::nlohmann_json PRIVATE $<BUILD_INTERFACE:magcal_warnings>)
