add_library(magcal_orbit
  tle.cpp
  sgp4.cpp
  deep_space.cpp
  frames.cpp
  track.cpp)
add_library(magcal::orbit ALIAS magcal_orbit)
target_link_libraries(magcal_orbit PUBLIC magcal_core magcal_geo PRIVATE $<BUILD_INTERFACE:magcal_warnings>)
