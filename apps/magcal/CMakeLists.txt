find_package(CLI11 REQUIRED)
# Each subcommand lives in its own cmd_<name>.cpp and is registered in main.cpp.
file(GLOB MAGCAL_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(magcal_cli main.cpp ${MAGCAL_CMD_SOURCES})
set_target_properties(magcal_cli PROPERTIES OUTPUT_NAME magcal
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(magcal_cli PRIVATE magcal::magcal CLI11::CLI11 magcal_warnings)
install(TARGETS magcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
