magcal_add_test(test_report_figure SOURCES test_ticks.cpp test_figure.cpp LIBS magcal_report)
magcal_add_test(test_report_document SOURCES test_document.cpp LIBS magcal_report)
magcal_add_test(test_report_terms SOURCES test_term_figures.cpp LIBS magcal_report magcal_sim)
magcal_add_test(test_report SOURCES test_report.cpp test_real_data_figures.cpp
  LIBS magcal_report magcal_workflow)
if(TARGET magcal_cli)
  magcal_add_test(test_report_cli SOURCES test_report_cli.cpp LIBS magcal_report)
  add_dependencies(test_report_cli magcal_cli)
endif()
