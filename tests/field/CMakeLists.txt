magcal_add_test(test_field
  SOURCES test_published_values.cpp
  LIBS magcal_field)
