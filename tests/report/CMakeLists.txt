magcal_add_test(test_report_figure SOURCES test_ticks.cpp test_figure.cpp LIBS magcal_report)
