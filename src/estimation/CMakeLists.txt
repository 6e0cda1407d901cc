add_library(magcal_estimation
  names.cpp
  closed_form.cpp
  magnitude_residual.cpp
  normal_equations.cpp
  diagnostics.cpp
  calibrate.cpp
  model_selection.cpp
  partial_sums.cpp)
add_library(magcal::estimation ALIAS magcal_estimation)
target_link_libraries(magcal_estimation PUBLIC magcal_core PRIVATE Threads::Threads magcal_warnings)
