#include "cli_main.h"

#include <iostream>

#include "commands.h"
#include "magcal/core/error.h"

namespace magcal::cli {

int RunCommandLine(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // CLI11 returns 0 for --help/--version; any other parse failure is a usage error.
    return code == 0 ? kExitOk : kExitUsage;
  } catch (const InputError& e) {
    std::cerr << "magcal: error: " << e.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "magcal: error: " << e.what() << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace magcal::cli
