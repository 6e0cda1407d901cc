#pragma once
#include <string>
#include <vector>
// Subcommand registration. Each cmd_<name>.cpp defines one Add<Name>Command; main.cpp calls them.
// The CLI is a thin layer: a command parses flags, calls the library, prints. No logic of its own.

#include <CLI/CLI.hpp>

namespace magcal::cli {

// Exit codes, documented in the README.
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;  ///< bad data, numerical failure, a job that could not be done
constexpr int kExitUsage = 2;    ///< unknown flag, malformed flag value, missing argument

void AddSimulateCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);
void AddApplyCommand(CLI::App& app);
void AddValidateCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);
void AddFieldCommand(CLI::App& app);
void AddOrbitCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddTrackCommand(CLI::App& app);
/// `args`: the command line as given (argv), handed to the report's helper program.
void AddReportCommand(CLI::App& app, std::vector<std::string> args);
void AddLogCommand(CLI::App& app);

}  // namespace magcal::cli
