if(TARGET magcal_cli)
  magcal_add_test(test_cli SOURCES test_cli.cpp LIBS magcal_workflow)
  add_dependencies(test_cli magcal_cli)
endif()
