magcal_add_test(test_realtime
  SOURCES test_corrector.cpp test_recursive_estimator.cpp test_export.cpp
  LIBS magcal_realtime magcal_sim nlohmann_json::nlohmann_json)
# Its own binary: it replaces the global operator new/delete with counting versions.
magcal_add_test(test_realtime_alloc
  SOURCES test_corrector_alloc.cpp
  LIBS magcal_realtime magcal_sim nlohmann_json::nlohmann_json)
