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
  cross_validation.cpp)
add_library(magcal::io ALIAS magcal_io)
# The io module uses calibrate.h's types (header only) but none of the estimation library's
# functions, so that reading and applying a calibration does not need the fitting code.
target_link_libraries(magcal_io PUBLIC magcal_core nlohmann_json::nlohmann_json
                      PRIVATE OpenSSL::Crypto magcal_warnings)
