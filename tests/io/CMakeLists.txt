magcal_add_test(test_io
  SOURCES test_csv_reader.cpp test_units_columns.cpp test_telemetry.cpp test_dataset_reader.cpp
          test_calibration_json.cpp test_files.cpp test_apply_validate.cpp test_bounded_json.cpp
  LIBS magcal_io magcal_sim Threads::Threads)
