# One static library per module; `magcal::magcal` links them all.
# Dependency order: core <- geo <- field, orbit; estimation <- sim, io <- realtime, report.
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
