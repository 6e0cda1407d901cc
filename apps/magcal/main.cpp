// magcal: attitude-independent magnetometer calibration, command line.
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "cli_main.h"
#include "commands.h"
#include "magcal/core/huge_pages.h"
#include "magcal/version.h"

namespace {

struct Command {
  const char* name;  // as the user types it (the name its Add function registers)
  std::function<void(CLI::App&)> add;
};

}  // namespace

int main(int argc, char** argv) {
  magcal::TuneHeapForLargeArrays();
  CLI::App app{"magcal: attitude-independent magnetometer calibration"};
  app.set_version_flag("--version", std::string("magcal ") + MAGCAL_VERSION_STRING);
  app.require_subcommand(1);

  using namespace magcal::cli;
  const std::vector<std::string> args(argv, argv + argc);
  // The subcommands, in the order of a user's workflow (the order of --help).
  const std::vector<Command> commands = {
      {"simulate", AddSimulateCommand},
      {"calibrate", AddCalibrateCommand},
      {"apply", AddApplyCommand},
      {"validate", AddValidateCommand},
      {"demo", AddDemoCommand},
      {"field", AddFieldCommand},
      {"orbit", AddOrbitCommand},
      {"track", AddTrackCommand},
      {"export", AddExportCommand},
      {"report", [&args](CLI::App& a) { AddReportCommand(a, args); }},
      {"log", AddLogCommand},
  };
  // Only the command named first is built when there is one (building all eleven, with their
  // hundreds of flags, is most of the start-up's own time); otherwise all, for --help and for
  // the message about an unknown command.
  const Command* named = nullptr;
  for (const Command& c : commands) {
    if (argc > 1 && std::strcmp(argv[1], c.name) == 0) named = &c;
  }
  if (named) {
    named->add(app);
  } else {
    for (const Command& c : commands) c.add(app);
  }
  return RunCommandLine(app, argc, argv);
}
