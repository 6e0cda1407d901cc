magcal_add_test(test_workflow
  SOURCES test_dataset_reader.cpp test_calibration_json.cpp test_apply_validate.cpp
          test_realdata.cpp
  LIBS magcal_workflow magcal_sim Threads::Threads)
