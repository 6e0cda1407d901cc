magcal_add_test(test_estimation
  SOURCES test_residual.cpp test_closed_form.cpp test_calibrate.cpp test_degenerate.cpp
  test_normal_equations.cpp test_staged.cpp test_terms.cpp test_bias_drift.cpp
  test_many_channels.cpp test_avx2_kernel.cpp
  test_partial_sums.cpp test_dataset_view.cpp test_vector_calibration.cpp
  test_levenberg_marquardt.cpp
  LIBS magcal_estimation magcal_sim)
magcal_add_test(test_binned
  SOURCES test_binned.cpp test_bins.cpp
  LIBS magcal_estimation magcal_sim)
