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

# The AVX2 kernel's wide-register code is confined to functions of internal linkage, so that no
# linker choice between same-named symbols can run it on a CPU without AVX2
# (src/estimation/normal_equations_avx2.h); and the check does refuse an exported AVX2 function.
# Not in -march=native builds (every function may use wide registers there).
if(Python3_EXECUTABLE AND CMAKE_OBJDUMP AND CMAKE_NM AND NOT MAGCAL_NATIVE_ARCH
   AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(_check ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/check_avx2_symbols.py
             ${CMAKE_OBJDUMP} ${CMAKE_NM})
  add_test(NAME avx2_kernel_symbols
           COMMAND ${_check} normal_equations_avx2.cpp.o "$<TARGET_OBJECTS:magcal_estimation>"
           COMMAND_EXPAND_LISTS)
  add_library(avx2_leak_fixture OBJECT avx2_leak_fixture.cpp)
  add_test(NAME avx2_kernel_symbols_detects_leak
           COMMAND ${_check} avx2_leak_fixture.cpp.o "$<TARGET_OBJECTS:avx2_leak_fixture>"
           COMMAND_EXPAND_LISTS)
  set_tests_properties(avx2_kernel_symbols_detects_leak PROPERTIES
                       PASS_REGULAR_EXPRESSION "MagcalAvx2LeakFixture uses ymm/zmm registers")
endif()
