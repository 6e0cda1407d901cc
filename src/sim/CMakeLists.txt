add_library(magcal_sim simulator.cpp)
add_library(magcal::sim ALIAS magcal_sim)
target_link_libraries(magcal_sim PUBLIC magcal_core PRIVATE magcal_field magcal_orbit $<BUILD_INTERFACE:magcal_warnings>)
