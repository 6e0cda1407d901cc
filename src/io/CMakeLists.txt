find_package(OpenSSL REQUIRED COMPONENTS Crypto)
add_library(magcal_io
  csv_reader.cpp
  csv_writer.cpp
  units.cpp
  columns.cpp
  telemetry.cpp
  dataset_reader.cpp
  reference_model.cpp
  calibration_json.cpp
  atomic_file.cpp
  sha256.cpp
  apply.cpp
  cross_validation.cpp
  calibration_summary.cpp
  simulated_csv.cpp
  pass_config_json.cpp
  bounded_json.cpp
  output_paths.cpp)
add_library(magcal::io ALIAS magcal_io)
# The io module uses calibrate.h's types (header only); `apply` corrects through the real-time
# Corrector so that a calibrated stream equals flight code's output bit for bit.
target_link_libraries(magcal_io PUBLIC magcal_core magcal_sim magcal_geo nlohmann_json::nlohmann_json
                      PRIVATE magcal_realtime OpenSSL::Crypto magcal_warnings)
# Reference magnitudes from a geomagnetic model (and positions from a TLE) when those modules
# are part of the build.
if(TARGET magcal_field)
  target_link_libraries(magcal_io PRIVATE magcal_field)
  target_compile_definitions(magcal_io PRIVATE MAGCAL_IO_HAS_FIELD=1)
  if(TARGET magcal_orbit)
    target_link_libraries(magcal_io PRIVATE magcal_orbit)
    target_compile_definitions(magcal_io PRIVATE MAGCAL_IO_HAS_ORBIT=1)
  endif()
endif()
