# A timed run (not a Google Benchmark): the first writes to fresh memory, per way of obtaining it.
add_executable(first_touch first_touch.cpp)
target_link_libraries(first_touch PRIVATE magcal_core)
set_target_properties(first_touch PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
