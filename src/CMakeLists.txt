# One static library per module; `magcal::magcal` links them all.
# Dependency order: core <- geo <- field, orbit; core <- estimation <- sim, io <- realtime, report.
set(MAGCAL_MODULES core geo field orbit estimation sim io realtime report)
set(MAGCAL_PRESENT_MODULES "")
foreach(m IN LISTS MAGCAL_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
    list(APPEND MAGCAL_PRESENT_MODULES magcal_${m})
  endif()
endforeach()

add_library(magcal INTERFACE)
add_library(magcal::magcal ALIAS magcal)
target_link_libraries(magcal INTERFACE ${MAGCAL_PRESENT_MODULES})

# Installation and the CMake package (find_package(magcal)).
include(CMakePackageConfigHelpers)
install(TARGETS ${MAGCAL_PRESENT_MODULES} magcal magcal_warnings EXPORT magcalTargets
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
