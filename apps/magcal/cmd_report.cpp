// magcal report: a calibration and the user's data sets -> figures (PNG, SVG) and a summary
// (Markdown, HTML) in a directory. The flags are parsed here; the work is in the report plugin
// (report_plugin.cpp), loaded only when the command runs.
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "plugin_loader.h"
#include "report_flags.h"

namespace magcal::cli {

void AddReportCommand(CLI::App& app) {
  auto f = std::make_shared<ReportFlags>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Figures (PNG, SVG) and a summary (Markdown, HTML) of a calibration on data sets");
  cmd->add_option("calibration", f->calibration, "calibration JSON")->required();
  cmd->add_option("inputs", f->inputs,
                  "data CSVs; the figures show the first, all are "
                  "cross-validated")
      ->required();
  cmd->add_option("-o,--output", f->output, "report directory (default: report)");
  cmd->add_option("--title", f->title, "title of the summary");
  cmd->add_option("--noise-floor", f->noise_floor_nT,
                  "stated noise floor (nT, 1 sigma), drawn on the residual histogram");
  cmd->add_flag("--compare-levels", f->compare_levels,
                "fit the model levels the calibration file lacks on the first data set");
  cmd->add_flag("--no-svg", f->no_svg, "write PNG figures only");
  cmd->add_option("--width", f->width_px, "figure width in pixels (1000)");
  cmd->add_option("--height", f->height_px, "figure height in pixels (560)");
  f->data.Register(cmd, /*reference=*/true);
  f->progress.Register(cmd);
  cmd->callback([f] {
    const auto run = reinterpret_cast<RunReportFn>(
        LoadPluginSymbol(kReportPluginFile, kReportPluginSymbol));
    run(*f);
  });
}

}  // namespace magcal::cli
