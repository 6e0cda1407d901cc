#pragma once
// Progress of long work on stderr, when stderr is a terminal (or --progress), never on stdout
// and never mixed into a data output: "reading big.csv: 1.20 of 3.02 GB (40%), 310 MB/s, 6 s
// left", rewritten in place a few times per second.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "CLI/CLI.hpp"
#include "magcal/core/progress.h"

namespace magcal::cli {

struct ProgressFlags {
  bool force = false;  ///< --progress: show it even if stderr is not a terminal
  bool quiet = false;  ///< --quiet: never show it

  void Register(CLI::App* cmd) {
    auto* p = cmd->add_flag("--progress", force,
                            "show progress on stderr even when it is not a terminal");
    cmd->add_flag("--quiet", quiet, "show no progress (default: shown when stderr is a terminal)")
        ->excludes(p);
  }

  /// The callback to give the library; empty when nothing is to be shown.
  ProgressCallback Callback() const;
};

namespace detail {

inline std::string Amount(double v, const char* unit) {
  char buf[64];
  if (std::string(unit) == "bytes") {
    if (v >= 1e9) std::snprintf(buf, sizeof buf, "%.2f GB", v / 1e9);
    else std::snprintf(buf, sizeof buf, "%.1f MB", v / 1e6);
  } else {
    std::snprintf(buf, sizeof buf, "%.0f %s", v, unit);
  }
  return buf;
}

struct ProgressState {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last{};
  bool shown = false;
};

inline void ShowProgress(ProgressState& s, const Progress& p) {
  using Clock = std::chrono::steady_clock;
  const auto now = Clock::now();
  if (!p.finished && s.shown && now - s.last < std::chrono::milliseconds(200)) return;
  const double elapsed = std::chrono::duration<double>(now - s.start).count();
  if (!s.shown && p.finished && elapsed < 0.5) return;  // quick work: nothing to show
  s.last = now;
  s.shown = true;
  const double rate = elapsed > 0 ? static_cast<double>(p.done) / elapsed : 0.0;
  std::string line = p.phase + ": " + Amount(static_cast<double>(p.done), p.unit);
  if (p.total > 0) {
    char pct[32];
    std::snprintf(pct, sizeof pct, " (%.0f%%)", 100.0 * static_cast<double>(p.done) /
                                                    static_cast<double>(p.total));
    line += " of " + Amount(static_cast<double>(p.total), p.unit) + pct;
  }
  if (rate > 0) line += ", " + Amount(rate, p.unit) + "/s";
  if (p.total > p.done && rate > 0) {
    char left[32];
    std::snprintf(left, sizeof left, ", %.0f s left", static_cast<double>(p.total - p.done) / rate);
    line += left;
  }
  if (p.finished) line += ", done in " + std::to_string(static_cast<int>(elapsed + 0.5)) + " s";
  std::fprintf(stderr, "\r%s\033[K%s", line.c_str(), p.finished ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace detail

inline ProgressCallback ProgressFlags::Callback() const {
  if (quiet || (!force && !::isatty(STDERR_FILENO))) return {};
  auto state = std::make_shared<detail::ProgressState>();
  return [state](const Progress& p) { detail::ShowProgress(*state, p); };
}

}  // namespace magcal::cli
