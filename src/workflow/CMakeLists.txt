# The application layer: composes io tables, reference magnitudes (field model o SGP4), fits,
# cross-validation and apply into the jobs the CLI and the Python module run.
add_library(magcal_workflow
  column_resolution.cpp
  dataset_reader.cpp
  log_dataset.cpp
  reference_model.cpp
  attitude_reference.cpp
  calibration_json.cpp
  alignment_json.cpp
  calibration_bins.cpp
  calibration_summary.cpp
  cross_validation.cpp
  apply.cpp
  apply_chunks.cpp
  apply_row.cpp
  level_terms.cpp
  simulated_csv.cpp
  pass_config_json.cpp
  plausibility.cpp
  export_calibration.cpp
  calibration_reuse.cpp
  staged_fit.cpp
  field_table.cpp
  orbit_table.cpp
  calibrate/calibrate_request.cpp
  calibrate/calibrate_job.cpp)
add_library(magcal::workflow ALIAS magcal_workflow)
# `apply` corrects through the real-time Corrector so that a calibrated stream equals flight
# code's output bit for bit.
target_link_libraries(magcal_workflow
  PUBLIC magcal_io magcal_estimation magcal_sim magcal_field magcal_orbit magcal_geo magcal_core
         nlohmann_json::nlohmann_json
  PRIVATE magcal_realtime $<BUILD_INTERFACE:magcal_warnings>)
