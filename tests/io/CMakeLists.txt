magcal_add_test(test_io
  SOURCES test_csv_reader.cpp test_units_columns.cpp test_telemetry.cpp test_files.cpp
  LIBS magcal_io Threads::Threads)
