add_library(magcal_core
  error.cpp
  sensor_model.cpp
  dataset.cpp
  time.cpp
  bounded_input.cpp
  format.cpp
  sphere_grid.cpp
  attitude.cpp
  huge_pages.cpp
  statistics.cpp
  text.cpp)
add_library(magcal::core ALIAS magcal_core)
target_include_directories(magcal_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magcal_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:magcal_warnings>)
