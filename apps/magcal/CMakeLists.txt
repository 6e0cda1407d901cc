find_package(CLI11 REQUIRED)
# Each subcommand lives in its own cmd_<name>.cpp and is registered in main.cpp.
file(GLOB MAGCAL_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(magcal_cli main.cpp plugin_loader.cpp ${MAGCAL_CMD_SOURCES})
set_target_properties(magcal_cli PROPERTIES OUTPUT_NAME magcal
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Every module but report: the drawing libraries (Cairo, fontconfig, freetype, X11) are in the
# report plugin, loaded by `magcal report` only, so that the other commands start in a few ms.
set(MAGCAL_CLI_MODULES "")
foreach(m core geo field orbit estimation sim io realtime workflow)
  if(TARGET magcal_${m})
    list(APPEND MAGCAL_CLI_MODULES magcal_${m})
  endif()
endforeach()
target_link_libraries(magcal_cli PRIVATE ${MAGCAL_CLI_MODULES} CLI11::CLI11 ${CMAKE_DL_LIBS}
                      magcal_warnings)
file(RELATIVE_PATH MAGCAL_PLUGIN_RELATIVE_DIR "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}"
     "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/magcal")
target_compile_definitions(magcal_cli PRIVATE
                           MAGCAL_PLUGIN_RELATIVE_DIR="${MAGCAL_PLUGIN_RELATIVE_DIR}")
install(TARGETS magcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The report command's work (report_plugin.cpp), beside the executable in the build tree.
if(TARGET magcal_report)
  add_library(magcal_report_plugin MODULE report_plugin.cpp)
  set_target_properties(magcal_report_plugin PROPERTIES PREFIX "" OUTPUT_NAME magcal-report
                        LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_link_libraries(magcal_report_plugin PRIVATE magcal_report magcal_workflow CLI11::CLI11
                        magcal_warnings)
  # Keep the static libraries' symbols inside the module.
  target_link_options(magcal_report_plugin PRIVATE -Wl,--exclude-libs,ALL)
  add_dependencies(magcal_cli magcal_report_plugin)
  install(TARGETS magcal_report_plugin LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/magcal)
endif()
