# Calibration benchmarks (not tests). Run from the build tree, e.g.
#   ./bench/bench_estimation --benchmark_filter=Rax
#   /usr/bin/time -v ./bench/fit_large 10000000 4 2
magcal_add_bench(bench_estimation SOURCES bench_calibrate.cpp LIBS magcal_estimation magcal_sim)

# Whole-fit timing and peak memory at large N (its own main: reports peak RSS / input bytes).
add_executable(fit_large fit_large.cpp)
target_link_libraries(fit_large PRIVATE magcal_estimation)
set_target_properties(fit_large PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)

# The same fit with Ceres Solver, timed against ours on the same data ("choose the solver by
# measurement"); bench-only, the library does not depend on Ceres.
find_package(Ceres QUIET)
if(Ceres_FOUND)
  magcal_add_bench(bench_estimation_ceres SOURCES bench_ceres.cpp
                   LIBS magcal_estimation magcal_sim Ceres::ceres)
endif()
