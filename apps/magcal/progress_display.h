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

// One phase at a time (reading, then each fit): a new phase starts its own line and clock.
struct ProgressState {
  bool force = false;  // --progress: show quick phases too
  bool tty = true;     // stderr is a terminal: rewrite one line; else a line per report
  std::string phase;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last{};
  bool shown = false;     // a line of this phase is on the screen
  bool finished = false;  // the phase has ended (its line, if shown, with a line end)
};

// "fitting, level full: 4 iterations, 1.3 s each" (or "..., 25 ms each").
inline std::string IterationsText(const Progress& p, double elapsed) {
  char buf[96];
  const double each = p.done > 0 ? elapsed / static_cast<double>(p.done) : 0.0;
  const bool seconds = each >= 1.0;
  std::snprintf(buf, sizeof buf, ": %zu iteration%s, %.2g %s each", p.done, p.done == 1 ? "" : "s",
                seconds ? each : each * 1e3, seconds ? "s" : "ms");
  return p.phase + buf;
}

// On a terminal the line is rewritten in place (carriage return, erase to the end of the line)
// and ended when the phase ends; elsewhere each report is a line of its own.
inline void Emit(const ProgressState& s, const std::string& line) {
  if (s.tty) {
    std::fprintf(stderr, "\r%s\033[K%s", line.c_str(), s.finished ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

inline void ShowProgress(ProgressState& s, const Progress& p) {
  using Clock = std::chrono::steady_clock;
  const auto now = Clock::now();
  // A new phase, or the same one again after it finished (a refit): a new line and clock.
  if (p.phase != s.phase || s.finished) {
    if (s.tty && s.shown && !s.finished) std::fputc('\n', stderr);
    s = ProgressState{s.force, s.tty, p.phase, now};
  }
  // A terminal line is rewritten 5 times a second; a log gets a line every 2 s (the first one
  // 2 s into the phase) and one at its end.
  const auto every = std::chrono::milliseconds(s.tty ? 200 : 2000);
  const auto since = s.shown || s.tty ? s.last : s.start;
  if (!p.finished && now - since < every) return;
  const double elapsed = std::chrono::duration<double>(now - s.start).count();
  if (!s.shown && !s.force && elapsed < 0.5) {  // quick work: nothing to show
    s.finished = p.finished;
    return;
  }
  s.last = now;
  s.shown = true;
  s.finished = p.finished;
  if (std::string(p.unit) == "iterations") return Emit(s, IterationsText(p, elapsed));
  const double rate = elapsed > 0 ? static_cast<double>(p.done) / elapsed : 0.0;
  std::string line = p.phase + ": " + Amount(static_cast<double>(p.done), p.unit);
  if (p.total > 0) {
    char pct[32];
    std::snprintf(pct, sizeof pct, " (%.0f%%)", 100.0 * static_cast<double>(p.done) /
                                                    static_cast<double>(p.total));
    line += " of " + Amount(static_cast<double>(p.total), p.unit) + pct;
  }
  const std::string unit = p.unit;
  if (rate > 0 && (unit == "bytes" || unit == "samples"))
    line += ", " + Amount(rate, p.unit) + "/s";
  if (p.total > p.done && rate > 0) {
    char left[32];
    std::snprintf(left, sizeof left, ", %.0f s left", static_cast<double>(p.total - p.done) / rate);
    line += left;
  }
  if (p.finished) {
    char took[40];
    std::snprintf(took, sizeof took, ", done in %.1f s", elapsed);
    line += took;
  }
  Emit(s, line);
}

}  // namespace detail

inline ProgressCallback ProgressFlags::Callback() const {
  if (quiet || (!force && !::isatty(STDERR_FILENO))) return {};
  auto state = std::make_shared<detail::ProgressState>();
  state->force = force;
  state->tty = ::isatty(STDERR_FILENO) != 0;
  return [state](const Progress& p) { detail::ShowProgress(*state, p); };
}

}  // namespace magcal::cli
