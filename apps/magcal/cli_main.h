#pragma once
// The command line's top level, shared by `magcal` and its helper programs: parse, run the
// subcommand, and map what went wrong to the exit codes (0 ok, 1 the data or a numerical
// failure, 2 usage) with one "magcal: error: ..." line.
#include <CLI/CLI.hpp>

namespace magcal::cli {

/// Parses argv into `app` and runs the chosen subcommand's callback; returns the exit code.
int RunCommandLine(CLI::App& app, int argc, char** argv);

/// After a command: kExitOk if everything written to standard output reached it, else one
/// "magcal: error: writing to standard output failed" line and kExitFailure.
int CheckStandardOutput();

}  // namespace magcal::cli
