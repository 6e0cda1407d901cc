#pragma once
// Runs the built `magcal` binary (MAGCAL_CLI_PATH) as a user would, for the CLI tests.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace magcal::testing {

struct CliResult {
  int status = -1;  ///< exit code, -1 if the process did not exit normally
  std::string out;  ///< standard output (and standard error when merged)
};

/// Runs `magcal <args>` through the shell with `stdin_text` (if any, else /dev/null) on its
/// standard input; standard error is merged into `out` when `merge_stderr`, else discarded.
inline CliResult RunCli(const std::string& args, bool merge_stderr = false,
                        const std::string& stdin_text = {}) {
  std::string input = "/dev/null";
  if (!stdin_text.empty()) {
    input = ::testing::TempDir() + "magcal_cli_stdin_" + std::to_string(::getpid()) + ".txt";
    std::ofstream(input) << stdin_text;
  }
  const std::string cmd = std::string("'") + MAGCAL_CLI_PATH + "' " + args + " < '" + input + "'" +
                          (merge_stderr ? " 2>&1" : " 2>/dev/null");
  CliResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace magcal::testing
