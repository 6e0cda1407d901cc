magcal_add_test(test_realtime
  SOURCES test_corrector.cpp test_recursive_estimator.cpp test_export.cpp
          test_track.cpp
  LIBS magcal_realtime magcal_sim nlohmann_json::nlohmann_json)
# Its own binary: it replaces the global operator new/delete with counting versions.
magcal_add_test(test_realtime_alloc
  SOURCES test_corrector_alloc.cpp
  LIBS magcal_realtime magcal_sim nlohmann_json::nlohmann_json)

# Corrector == generated C header == C API, bit for bit, the header generated at build time by
# the library's exporter and compiled as C99 by the C compiler.
add_executable(gen_c_header_reference gen_c_header_reference.cpp)
target_link_libraries(gen_c_header_reference PRIVATE magcal_realtime magcal_sim magcal_warnings)
set(MAGCAL_RT_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_command(
  OUTPUT ${MAGCAL_RT_GEN_DIR}/magcal_cal_test.h ${MAGCAL_RT_GEN_DIR}/reference.txt
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MAGCAL_RT_GEN_DIR}
  COMMAND gen_c_header_reference ${MAGCAL_RT_GEN_DIR}
  DEPENDS gen_c_header_reference
  COMMENT "Generating the C header test's header and reference outputs")
add_executable(check_c_header check_c_header.c ${MAGCAL_RT_GEN_DIR}/magcal_cal_test.h
                              ${MAGCAL_RT_GEN_DIR}/reference.txt)
set_target_properties(check_c_header PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_include_directories(check_c_header PRIVATE ${MAGCAL_RT_GEN_DIR} ${PROJECT_SOURCE_DIR}/include)
target_compile_options(check_c_header PRIVATE -Wall -Wextra -Wpedantic -Werror -ffp-contract=off)
add_test(NAME realtime_c_header_matches_corrector
         COMMAND check_c_header ${MAGCAL_RT_GEN_DIR}/reference.txt)

# The commands end to end (export, track) and apply == Corrector to the last printed digit.
if(TARGET magcal_cli)
  magcal_add_test(test_realtime_cli SOURCES test_realtime_cli.cpp LIBS magcal_workflow)
  add_dependencies(test_realtime_cli magcal_cli)
endif()
