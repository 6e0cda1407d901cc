magcal_add_test(test_field
  SOURCES test_published_values.cpp test_identities.cpp test_model_files.cpp
  LIBS magcal_field)
