magcal_add_test(test_io
  SOURCES test_csv_reader.cpp test_units_columns.cpp test_telemetry.cpp test_files.cpp test_csv_parallel.cpp
          test_bounded_json.cpp test_output_paths.cpp test_line_numbers.cpp
          test_csv_line_blocks.cpp test_fixed_number.cpp test_async_sha256.cpp
  LIBS magcal_io Threads::Threads)
magcal_add_test(test_logs
  SOURCES test_ulog.cpp test_dataflash.cpp
  LIBS magcal_io)
