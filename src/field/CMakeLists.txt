add_library(magcal_field
  gauss_coefficients.cpp
  field_elements.cpp
  spherical_harmonics.cpp
  magnetic_model.cpp
  model_file.cpp
  md5.cpp
  reference.cpp
  tables/igrf14.cpp
  tables/wmm2025.cpp)
add_library(magcal::field ALIAS magcal_field)
target_include_directories(magcal_field PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(magcal_field PUBLIC magcal_geo magcal_core Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:magcal_warnings>)
