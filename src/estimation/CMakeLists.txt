add_library(magcal_estimation
  names.cpp
  closed_form.cpp
  magnitude_residual.cpp
  normal_equations.cpp
  normal_equations_avx2.cpp
  diagnostics.cpp
  terms.cpp
  parameters.cpp
  start.cpp
  term_diagnostics.cpp
  levenberg_marquardt.cpp
  refine.cpp
  fit_common.cpp
  fit_extended.cpp
  calibrate.cpp
  bias_drift.cpp
  model_selection.cpp
  partial_sums.cpp
  vector_residual.cpp
  vector_attitude_check.cpp
  vector_calibration.cpp

  bins.cpp
  block_normal.cpp
  binned_problem.cpp
  binned_refine.cpp
  binned_fit.cpp)
add_library(magcal::estimation ALIAS magcal_estimation)
target_link_libraries(magcal_estimation PUBLIC magcal_core PRIVATE Threads::Threads $<BUILD_INTERFACE:magcal_warnings>)
