add_library(magcal_realtime
  corrector.cpp
  export.cpp
  recursive_estimator.cpp
  track.cpp)
add_library(magcal::realtime ALIAS magcal_realtime)
target_link_libraries(magcal_realtime PUBLIC magcal_core magcal_estimation PRIVATE nlohmann_json::nlohmann_json $<BUILD_INTERFACE:magcal_warnings>)
# The correction must give the same bits as the C API compiled by a C compiler and as the
# exported header: no contraction of a*b + c into fused multiply-adds.
target_compile_options(magcal_realtime PRIVATE -ffp-contract=off)
