find_package(GTest REQUIRED)
include(GoogleTest)

# magcal_add_test(<name> SOURCES ... [LIBS ...]): one GoogleTest executable, its cases in CTest.
function(magcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main magcal_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    MAGCAL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  if(TARGET magcal_cli)
    target_compile_definitions(${name} PRIVATE MAGCAL_CLI_PATH="$<TARGET_FILE:magcal_cli>")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(m layering core geo sim estimation field orbit io realtime report workflow cli consumer)
  add_subdirectory(${m})
endforeach()
