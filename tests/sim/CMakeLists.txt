magcal_add_test(test_sim SOURCES test_simulator.cpp LIBS magcal_sim magcal_field magcal_geo)
