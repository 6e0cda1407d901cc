# The application layer: composes io tables, reference magnitudes (field model o SGP4), fits,
# cross-validation and apply into the jobs the CLI and the Python module run.
add_library(magcal_workflow
  calibrate/calibrate_request.cpp
  calibrate/calibrate_job.cpp
  calibrate/staged_fit.cpp
  calibrate/plausibility.cpp
  calibrate/calibration_summary.cpp
  dataset/dataset_reader.cpp
  dataset/log_dataset.cpp
  dataset/column_resolution.cpp
  dataset/reference_model.cpp
  dataset/attitude_reference.cpp
  file/calibration_json.cpp
  file/alignment_json.cpp
  file/calibration_bins.cpp
  apply/apply.cpp
  apply/apply_chunks.cpp
  apply/apply_row.cpp
  apply/level_terms.cpp
  validate/cross_validation.cpp
  validate/calibration_reuse.cpp
  export/export_calibration.cpp
  simulate/simulated_csv.cpp
  simulate/pass_config_json.cpp
  tables/field_table.cpp
  tables/orbit_table.cpp)
add_library(magcal::workflow ALIAS magcal_workflow)
# Grouped by use case (calibrate, dataset, file, apply, validate, export, simulate, tables);
# private headers are included by their group ("apply/apply_row.h").
target_include_directories(magcal_workflow PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# `apply` corrects through the real-time Corrector so that a calibrated stream equals flight
# code's output bit for bit.
target_link_libraries(magcal_workflow
  PUBLIC magcal_io magcal_estimation magcal_sim magcal_field magcal_orbit magcal_geo magcal_core
         nlohmann_json::nlohmann_json
  PRIVATE magcal_realtime $<BUILD_INTERFACE:magcal_warnings>)
