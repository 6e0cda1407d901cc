#pragma once
// The one runner of the built `magcal` binary (MAGCAL_CLI_PATH) for every CLI test: runs it as a
// user would, through the shell, in a chosen directory, and captures its exit code, standard
// output and standard error. Its own temporary files (captured streams, standard input) live in
// a private directory that is removed before it returns.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace magcal::testing {

struct CliResult {
  int status = -1;  ///< exit code, -1 if the process did not exit normally
  std::string out;  ///< standard output (and standard error when merged)
  std::string err;  ///< standard error (empty when merged)
};

/// How to run it. Defaults: in the current directory, standard input from /dev/null, standard
/// error kept apart.
struct CliOptions {
  std::string workdir;     ///< working directory ("" = the current one)
  std::string stdin_file;  ///< file on standard input ("" = stdin_text, or /dev/null)
  std::string stdin_text;  ///< text on standard input when no stdin_file
  bool merge_stderr = false;
};

namespace cli_detail {
inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
inline std::string Quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace cli_detail

/// Runs `magcal <args>` (`args` as a shell would split them) with `options`.
inline CliResult RunCli(const std::string& args, const CliOptions& options) {
  namespace fs = std::filesystem;
  std::string templ = (fs::temp_directory_path() / "magcal_run_cli_XXXXXX").string();
  if (::mkdtemp(templ.data()) == nullptr) return {};
  const fs::path tmp = templ;
  std::string input = "/dev/null";
  if (!options.stdin_file.empty()) {
    input = options.stdin_file;
  } else if (!options.stdin_text.empty()) {
    input = (tmp / "stdin").string();
    std::ofstream(input, std::ios::binary) << options.stdin_text;
  }
  const fs::path out = tmp / "stdout", err = tmp / "stderr";
  std::string cmd;
  if (!options.workdir.empty()) cmd = "cd " + cli_detail::Quote(options.workdir) + " && ";
  cmd += cli_detail::Quote(MAGCAL_CLI_PATH) + " " + args + " < " + cli_detail::Quote(input) +
         " > " + cli_detail::Quote(out.string()) +
         (options.merge_stderr ? std::string(" 2>&1") : " 2> " + cli_detail::Quote(err.string()));
  const int st = std::system(cmd.c_str());
  CliResult r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = cli_detail::Slurp(out);
  if (!options.merge_stderr) r.err = cli_detail::Slurp(err);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return r;
}

/// Shorthand: in the current directory, `stdin_text` (if any, else /dev/null) on standard input;
/// standard error merged into `out` when `merge_stderr`.
inline CliResult RunCli(const std::string& args, bool merge_stderr = false,
                        const std::string& stdin_text = {}) {
  CliOptions o;
  o.merge_stderr = merge_stderr;
  o.stdin_text = stdin_text;
  return RunCli(args, o);
}

}  // namespace magcal::testing
