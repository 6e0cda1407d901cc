# One static library per module; `magcal::magcal` links them all. The dependency graph (each
# module links only the ones named; none includes a header of a module that is not below it):
#
#   core                      sensor model, Dataset, errors, time
#   geo        <- core        WGS84 geodesy
#   field      <- geo         IGRF / WMM synthesis
#   orbit      <- geo         TLE, SGP4/SDP4, frames
#   estimation <- core        closed-form start, Levenberg-Marquardt, diagnostics, model levels
#   sim        <- field orbit simulated passes with known truth
#   io         <- core        bytes <-> tables: CSV, units, column names, atomic files, SHA-256
#   realtime   <- estimation  Corrector, C API, flight export, recursive estimator
#   report     <- estimation  figures and summaries
#   workflow   <- io field orbit estimation sim realtime
#                             the application layer the CLI and the Python module call
#
# tools/check_layers.cmake (run as the test `layering`) fails when a source includes a header of
# a module it does not depend on.
set(MAGCAL_MODULES core geo field orbit estimation sim io realtime report workflow)
foreach(m IN LISTS MAGCAL_MODULES)
  add_subdirectory(${m})
endforeach()
list(TRANSFORM MAGCAL_MODULES PREPEND magcal_ OUTPUT_VARIABLE MAGCAL_MODULE_TARGETS)
# Installed under the names of the in-tree aliases: magcal::core, ..., magcal::magcal. Each
# target carries its C++ standard to its users (a consumer need not set CMAKE_CXX_STANDARD).
foreach(m IN LISTS MAGCAL_MODULES)
  set_target_properties(magcal_${m} PROPERTIES EXPORT_NAME ${m})
  target_compile_features(magcal_${m} PUBLIC cxx_std_20)
endforeach()

add_library(magcal INTERFACE)
add_library(magcal::magcal ALIAS magcal)
target_link_libraries(magcal INTERFACE ${MAGCAL_MODULE_TARGETS})

# Installation and the CMake package (find_package(magcal)).
include(CMakePackageConfigHelpers)
# The warnings target is the build's own (linked as $<BUILD_INTERFACE:...>): not exported.
install(TARGETS ${MAGCAL_MODULE_TARGETS} magcal EXPORT magcalTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/magcal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/magcal/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/magcal)
install(EXPORT magcalTargets NAMESPACE magcal::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/magcal)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/magcalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/magcalConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/magcal)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/magcalConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/magcalConfig.cmake ${PROJECT_BINARY_DIR}/magcalConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/magcal)

# The layering as CMake sees it, for tools/check_layers.cmake: "module:dep;dep;..." per line,
# taken from each module's link libraries (PUBLIC and PRIVATE).
set(_magcal_layers "")
foreach(m IN LISTS MAGCAL_MODULES)
  get_target_property(_libs magcal_${m} LINK_LIBRARIES)
  set(_deps "")
  foreach(l IN LISTS _libs)
    if(l MATCHES "^magcal_([a-z]+)$" AND NOT l STREQUAL "magcal_warnings")
      list(APPEND _deps ${CMAKE_MATCH_1})
    endif()
  endforeach()
  string(APPEND _magcal_layers "${m}:${_deps}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/magcal_layers.txt "${_magcal_layers}")
