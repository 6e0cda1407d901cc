# Reports: figures (Cairo, PNG and SVG) and summaries (Markdown, HTML) of a calibration.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)

add_library(magcal_report
  palette.cpp
  ticks.cpp
  figure.cpp
  image_stats.cpp
  coverage.cpp
  analysis.cpp
  figures.cpp
  term_figures.cpp
  time_axis.cpp
  document.cpp
  summary.cpp
  report.cpp)
add_library(magcal::report ALIAS magcal_report)
target_link_libraries(magcal_report PUBLIC magcal_core magcal_estimation
                      PRIVATE PkgConfig::CAIRO $<BUILD_INTERFACE:magcal_warnings>)
