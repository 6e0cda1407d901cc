magcal_add_test(test_geo SOURCES test_wgs84.cpp LIBS magcal_geo)
