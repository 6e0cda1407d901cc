# Bytes <-> tables: CSV reading and writing, units, column names, telemetry merge by time, atomic
# output files, SHA-256. Depends on core only.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(magcal_io
  csv_reader.cpp
  csv_writer.cpp
  units.cpp
  columns.cpp
  telemetry.cpp
  atomic_file.cpp
  sha256.cpp
  time_column.cpp
  row_order.cpp)
add_library(magcal::io ALIAS magcal_io)
target_link_libraries(magcal_io PUBLIC magcal_core PRIVATE OpenSSL::Crypto magcal_warnings)
