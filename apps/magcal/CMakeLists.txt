find_package(CLI11 REQUIRED)
# Each subcommand lives in its own cmd_<name>.cpp and is registered in main.cpp.
file(GLOB MAGCAL_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(magcal_cli main.cpp cli_main.cpp helper_exec.cpp report_flags.cpp
               ${MAGCAL_CMD_SOURCES})
set_target_properties(magcal_cli PROPERTIES OUTPUT_NAME magcal
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Every module but report: the drawing libraries (Cairo, fontconfig, freetype, X11) are in the
# report's helper program, which `magcal report` runs, so that the other commands start in a few
# ms.
set(MAGCAL_CLI_MODULES "")
foreach(m core geo field orbit estimation sim io realtime workflow)
  if(TARGET magcal_${m})
    list(APPEND MAGCAL_CLI_MODULES magcal_${m})
  endif()
endforeach()
target_link_libraries(magcal_cli PRIVATE ${MAGCAL_CLI_MODULES} CLI11::CLI11
                      magcal_warnings)
file(RELATIVE_PATH MAGCAL_HELPER_RELATIVE_DIR "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}"
     "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBEXECDIR}/magcal")
target_compile_definitions(magcal_cli PRIVATE
                           MAGCAL_HELPER_RELATIVE_DIR="${MAGCAL_HELPER_RELATIVE_DIR}")
# A static executable starts in about a third of the time of one that loads libstdc++ (the
# dynamic loader's relocations and libstdc++'s start-up are most of a command's start-up here).
# Sanitizer runtimes need dynamic linking.
if(MAGCAL_STATIC_CLI)
  target_link_options(magcal_cli PRIVATE -static-pie)
endif()
install(TARGETS magcal_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The report command's helper program (report_main.cpp), beside the executable in the build tree.
if(TARGET magcal_report)
  add_executable(magcal_report_helper report_main.cpp cli_main.cpp report_flags.cpp)
  set_target_properties(magcal_report_helper PROPERTIES OUTPUT_NAME magcal-report
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(magcal_report_helper PRIVATE magcal_report magcal_workflow CLI11::CLI11
                        magcal_warnings)
  add_dependencies(magcal_cli magcal_report_helper)
  install(TARGETS magcal_report_helper RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/magcal)
endif()
