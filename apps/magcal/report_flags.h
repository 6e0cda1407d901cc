#pragma once
// The flags of `magcal report`, shared by the command (which parses them) and the report plugin
// (which runs it): the drawing libraries are loaded only when a report is drawn.
#include <string>
#include <vector>

#include "cli_common.h"
#include "progress_display.h"

namespace magcal::cli {

struct ReportFlags {
  std::string calibration;
  std::vector<std::string> inputs;
  std::string output = "report";
  std::string title = "magcal calibration report";
  double noise_floor_nT = 0.0;
  bool no_svg = false;
  bool compare_levels = false;
  int width_px = 1000;
  int height_px = 560;
  DatasetFlags data;
  ProgressFlags progress;
};

/// The plugin's entry point, looked up by name (extern "C": no mangling).
using RunReportFn = void (*)(const ReportFlags& flags);
inline constexpr const char* kReportPluginSymbol = "magcal_cli_run_report";
inline constexpr const char* kReportPluginFile = "magcal-report.so";

}  // namespace magcal::cli
