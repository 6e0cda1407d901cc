#pragma once
// The flags of `magcal report`, shared by the command (which checks them and hands the command
// line to the report's helper program) and the helper (which parses them again and draws): only
// the helper links the drawing libraries.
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
  bool force = false;  ///< replace an earlier report's files in the directory
  int width_px = 1000;
  int height_px = 560;
  DatasetFlags data;
  ProgressFlags progress;
};

/// Registers the report command's arguments and flags on `cmd`, bound to `f`.
void RegisterReportFlags(CLI::App* cmd, ReportFlags& f);

inline constexpr const char* kReportCommand = "report";
inline constexpr const char* kReportDescription =
    "Figures (PNG, SVG) and a summary (Markdown, HTML) of a calibration on data sets";
/// The helper program that draws reports (installed in <libexecdir>/magcal).
inline constexpr const char* kReportHelperFile = "magcal-report";

}  // namespace magcal::cli
