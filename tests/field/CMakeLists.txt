magcal_add_test(test_field
  SOURCES test_published_values.cpp test_identities.cpp test_model_files.cpp
  LIBS magcal_field)
if(TARGET magcal_cli)
  magcal_add_test(test_field_cli SOURCES test_field_cli.cpp)
  add_dependencies(test_field_cli magcal_cli)
endif()
