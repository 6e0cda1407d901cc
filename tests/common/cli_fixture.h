#pragma once
// The fixture of the CLI tests: a fresh temporary directory per test (removed after it), magcal
// run there through the one runner (run_cli.h), and the helpers every CLI test uses.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/run_cli.h"

namespace magcal::testing {

/// What a run of magcal gave.
struct Result {
  int code = -1;  ///< exit code, -1 if the process did not exit normally (a signal)
  std::string out, err;
};

inline bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

inline std::string ReadAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// RMS of b_cal_nT - bref_nT over the rows of a CSV written by `magcal apply` (nT); 1e300 for
/// a file without rows.
inline double AppliedRmse(const std::string& path) {
  std::ifstream in(path);
  std::string line, cell;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) header.push_back(cell);
  const auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), n) - header.begin());
  };
  const std::size_t cal = col("b_cal_nT"), ref = col("bref_nT");
  double ss = 0.0;
  long n = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ls(line);
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    if (f.size() <= std::max(cal, ref)) continue;
    const double r = std::stod(f[cal]) - std::stod(f[ref]);
    ss += r * r;
    ++n;
  }
  return n > 0 ? std::sqrt(ss / static_cast<double>(n)) : 1e300;
}

/// Where magcal runs and the files go: the temporary directory itself, or its subdirectory
/// "work" (for tests that list what a command left behind, with nothing else beside it).
enum class WorkDir { kTemporary, kSubdirectory };

class CliFixture : public ::testing::Test {
 protected:
  explicit CliFixture(WorkDir where = WorkDir::kTemporary) : where_(where) {}
  void SetUp() override {
    std::string templ = (std::filesystem::temp_directory_path() / "magcal_cli_XXXXXX").string();
    ASSERT_NE(::mkdtemp(templ.data()), nullptr);
    dir_ = templ;
    work_ = where_ == WorkDir::kSubdirectory ? dir_ / "work" : dir_;
    std::filesystem::create_directories(work_);
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  /// Runs `magcal ARGS` (a shell command line) in the work directory, `stdin_file` (if any) on
  /// its standard input.
  Result Run(const std::string& args, const std::string& stdin_file = "") {
    CliOptions o;
    o.workdir = work_.string();
    o.stdin_file = stdin_file;
    const CliResult c = RunCli(args, o);
    return {c.status, c.out, c.err};
  }
  /// Writes `text` to the work directory's file `name`; returns its path.
  std::string Write(const std::string& name, const std::string& text) {
    std::ofstream(work_ / name, std::ios::binary) << text;
    return (work_ / name).string();
  }
  /// The path of `name` in the work directory.
  std::string P(const std::string& name) const { return (work_ / name).string(); }
  /// The work directory's entries, sorted.
  std::vector<std::string> Entries() const {
    std::vector<std::string> v;
    for (const auto& e : std::filesystem::directory_iterator(work_)) {
      v.push_back(e.path().filename().string());
    }
    std::sort(v.begin(), v.end());
    return v;
  }

  std::filesystem::path dir_, work_;

 private:
  WorkDir where_;
};

}  // namespace magcal::testing
