cmake_minimum_required(VERSION 3.22)
project(magcal VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Attitude-independent magnetometer calibration")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Release by default for magcal's own build; a parent project (add_subdirectory, FetchContent)
# keeps its own choice.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Tests and benchmarks are magcal's own: off when magcal is a subproject (add_subdirectory,
# FetchContent) of another project.
option(MAGCAL_BUILD_TESTS "Build the unit and CLI tests" ${PROJECT_IS_TOP_LEVEL})
option(MAGCAL_BUILD_BENCH "Build the benchmarks (needs Google Benchmark)" ${PROJECT_IS_TOP_LEVEL})
option(MAGCAL_BUILD_APPS "Build the magcal command line" ON)
option(MAGCAL_BUILD_FUZZ "Build the fuzz targets (fuzz/; corpus replays in CTest)" OFF)
# The Python module: on by default when pybind11 and a Python 3 with numpy are found. A `python3`
# on PATH without numpy (e.g. a bare pyenv) falls back to the system /usr/bin/python3.
if(NOT DEFINED Python3_EXECUTABLE)
  find_program(MAGCAL_PYTHON_CANDIDATE NAMES python3)
  set(_magcal_numpy_rc 1)
  if(MAGCAL_PYTHON_CANDIDATE)
    execute_process(COMMAND ${MAGCAL_PYTHON_CANDIDATE} -c "import numpy"
                    RESULT_VARIABLE _magcal_numpy_rc OUTPUT_QUIET ERROR_QUIET)
  endif()
  if(NOT _magcal_numpy_rc EQUAL 0 AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module NumPy QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(_magcal_python_default ON)
else()
  set(_magcal_python_default OFF)
endif()
option(MAGCAL_BUILD_PYTHON "Build the Python module (pybind11, Python 3 with numpy)"
       ${_magcal_python_default})
option(MAGCAL_NATIVE_ARCH "Compile for this machine's CPU (-march=native): for benchmarks, not for packages" OFF)
if(MAGCAL_NATIVE_ARCH)
  add_compile_options(-march=native)
endif()
# Sanitizers for every target, e.g. address,undefined (tools/build-and-test.sh): any finding aborts.
set(MAGCAL_SANITIZE "" CACHE STRING "Sanitizers for every target (-fsanitize=...), e.g. address,undefined")
if(MAGCAL_SANITIZE)
  add_compile_options(-fsanitize=${MAGCAL_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MAGCAL_SANITIZE})
endif()
# The `magcal` executable linked statically (-static-pie): it then starts in about a third of the
# time (no dynamic loading of libstdc++). On where the linker can (Linux with the C library's
# static archive, as Debian's libc6-dev has), off with sanitizers (their runtimes are shared).
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_LINK_OPTIONS -static-pie)
check_cxx_source_compiles("#include <iostream>\nint main() { std::cout << 1; }"
                          MAGCAL_CAN_LINK_STATIC_PIE)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
set(_magcal_static_default OFF)
if(MAGCAL_CAN_LINK_STATIC_PIE AND NOT MAGCAL_SANITIZE)
  set(_magcal_static_default ON)
endif()
option(MAGCAL_STATIC_CLI "Link the magcal executable statically (fast start-up)"
       ${_magcal_static_default})

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Warnings for the project's own targets.
add_library(magcal_warnings INTERFACE)
target_compile_options(magcal_warnings INTERFACE -Wall -Wextra -Wpedantic
  # GCC 12 reports false -Wrestrict positives inside std::string's operator+ at -O2 and above
  # (GCC bug 105329); nothing in the project's code is concerned.
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)

configure_file(cmake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/include/magcal/version.h @ONLY)

add_subdirectory(src)
if(MAGCAL_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(MAGCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MAGCAL_BUILD_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "MAGCAL_BUILD_PYTHON needs pybind11 and Python 3 with numpy "
                        "(Debian: pybind11-dev python3-dev python3-numpy)")
  endif()
  add_subdirectory(python)
endif()
if(MAGCAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MAGCAL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
