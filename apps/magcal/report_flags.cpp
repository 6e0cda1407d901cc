// The flags of `magcal report` (report_flags.h), compiled into both programs.
#include "report_flags.h"

namespace magcal::cli {

void RegisterReportFlags(CLI::App* cmd, ReportFlags& f) {
  cmd->add_option("calibration", f.calibration, "calibration JSON")->required();
  cmd->add_option("inputs", f.inputs,
                  "data CSVs; the figures show the first, all are "
                  "cross-validated")
      ->required();
  cmd->add_option("-o,--output", f.output, "report directory (default: report)");
  cmd->add_option("--title", f.title, "title of the summary");
  cmd->add_option("--noise-floor", f.noise_floor_nT,
                  "stated noise floor (nT, 1 sigma), drawn on the residual histogram");
  cmd->add_flag("--compare-levels", f.compare_levels,
                "fit the model levels the calibration file lacks on the first data set");
  cmd->add_flag("--no-svg", f.no_svg, "write PNG figures only");
  cmd->add_flag("--force", f.force,
                "replace the files of an earlier report in the directory (default: refuse)");
  cmd->add_option("--width", f.width_px, "figure width in pixels (1000)");
  cmd->add_option("--height", f.height_px, "figure height in pixels (560)");
  f.data.Register(cmd, /*reference=*/true);
  f.progress.Register(cmd);
}

}  // namespace magcal::cli
