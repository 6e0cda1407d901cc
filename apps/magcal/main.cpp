// magcal: attitude-independent magnetometer calibration, command line.
#include "cli_main.h"
#include "commands.h"
#include "magcal/version.h"

int main(int argc, char** argv) {
  CLI::App app{"magcal: attitude-independent magnetometer calibration"};
  app.set_version_flag("--version", std::string("magcal ") + MAGCAL_VERSION_STRING);
  app.require_subcommand(1);

  // Registered subcommands (one line each; keep the order of a user's workflow).
  // MAGCAL_COMMANDS_BEGIN
  magcal::cli::AddSimulateCommand(app);
  magcal::cli::AddCalibrateCommand(app);
  magcal::cli::AddApplyCommand(app);
  magcal::cli::AddValidateCommand(app);
  magcal::cli::AddDemoCommand(app);
  magcal::cli::AddFieldCommand(app);
  magcal::cli::AddOrbitCommand(app);
  magcal::cli::AddTrackCommand(app);
  magcal::cli::AddExportCommand(app);
  magcal::cli::AddReportCommand(app, {argv, argv + argc});
  magcal::cli::AddLogCommand(app);
  // MAGCAL_COMMANDS_END

  return magcal::cli::RunCommandLine(app, argc, argv);
}
