#include "cli_main.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>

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
  return CheckStandardOutput();
}

int CheckStandardOutput() {
  // What could not be written (a full disk, a closed pipe) is a failure, not exit 0: the
  // summary or table the user relies on never arrived.
  std::cout.flush();
  const bool lost = !std::cout.good() || std::fflush(stdout) != 0 || std::ferror(stdout) != 0;
  if (!lost) return kExitOk;
  std::cerr << "magcal: error: writing to standard output failed"
            << (errno != 0 ? std::string(": ") + std::strerror(errno) : std::string()) << "\n";
  return kExitFailure;
}

}  // namespace magcal::cli
