// magcal: attitude-independent magnetometer calibration, command line.
#include <iostream>

#include "commands.h"
#include "magcal/core/error.h"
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
  magcal::cli::AddReportCommand(app);
  magcal::cli::AddLogCommand(app);
  // MAGCAL_COMMANDS_END

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 returns 0 for --help/--version; any other parse failure is a usage error.
    return code == 0 ? magcal::cli::kExitOk : magcal::cli::kExitUsage;
  } catch (const magcal::InputError& e) {
    std::cerr << "magcal: error: " << e.what() << "\n";
    return magcal::cli::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "magcal: error: " << e.what() << "\n";
    return magcal::cli::kExitFailure;
  }
  return magcal::cli::kExitOk;
}
