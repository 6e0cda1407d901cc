# Fuzz targets, one per parser. With MAGCAL_FUZZ_ENGINE=ON (clang) they link libFuzzer
# (fuzz/run.sh); otherwise they get a replay main() and CTest replays each corpus (corpus/NAME)
# through them, which the sanitizer build of tools/build-and-test.sh runs.
option(MAGCAL_FUZZ_ENGINE "Link the fuzz targets with libFuzzer (needs clang)" OFF)
set(MAGCAL_FUZZ_TARGETS csv_reader dataset calibration_json pass_config tle model_file flight_log)
foreach(t IN LISTS MAGCAL_FUZZ_TARGETS)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  # Every parser is in io or below, or in workflow (never report: no drawing libraries).
  target_link_libraries(fuzz_${t} PRIVATE magcal_workflow magcal_io magcal_field magcal_orbit
                        magcal_warnings)
  if(MAGCAL_FUZZ_ENGINE)
    target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${t} PRIVATE replay_main.cpp)
  endif()
  if(MAGCAL_BUILD_TESTS)
    add_test(NAME fuzz.replay.${t} COMMAND fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
    set_tests_properties(fuzz.replay.${t} PROPERTIES TIMEOUT 300)
  endif()
endforeach()
