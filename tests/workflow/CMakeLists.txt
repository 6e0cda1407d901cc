magcal_add_test(test_workflow
  SOURCES test_dataset_reader.cpp test_calibration_json.cpp test_apply_validate.cpp test_apply_chunks.cpp
          test_realdata.cpp test_vector_workflow.cpp test_calibration_bins.cpp
          test_calibrate_job.cpp
  LIBS magcal_workflow magcal_sim Threads::Threads)
magcal_add_test(test_log_dataset
  SOURCES test_log_dataset.cpp test_log_attitude.cpp
  LIBS magcal_workflow magcal_field)
target_compile_definitions(test_log_dataset PRIVATE
  MAGCAL_LOG_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/io/data/logs")
