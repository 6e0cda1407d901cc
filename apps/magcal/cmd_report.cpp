// magcal report: a calibration and the user's data sets -> figures (PNG, SVG) and a summary
// (Markdown, HTML) in a directory. The flags are checked here; the work is done by the helper
// program magcal-report (report_main.cpp), the only program that links the drawing libraries.
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "helper_exec.h"
#include "report_flags.h"

namespace magcal::cli {

void AddReportCommand(CLI::App& app, std::vector<std::string> args) {
  auto f = std::make_shared<ReportFlags>();
  CLI::App* cmd = app.add_subcommand(kReportCommand, kReportDescription);
  RegisterReportFlags(cmd, *f);
  // `f` lives as long as the command: its flags are parsed into it (the helper parses them again).
  cmd->callback([f, args = std::move(args)] { ExecHelper(kReportHelperFile, args); });
}

}  // namespace magcal::cli
