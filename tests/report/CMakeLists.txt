magcal_add_test(test_report_figure SOURCES test_ticks.cpp test_figure.cpp LIBS magcal_report)
magcal_add_test(test_report_document SOURCES test_document.cpp LIBS magcal_report)
magcal_add_test(test_report SOURCES test_report.cpp LIBS magcal_report magcal_io magcal_sim)
