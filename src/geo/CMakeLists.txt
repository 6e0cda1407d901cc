add_library(magcal_geo
  wgs84.cpp)
add_library(magcal::geo ALIAS magcal_geo)
target_include_directories(magcal_geo PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magcal_geo PUBLIC magcal_core Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:magcal_warnings>)
