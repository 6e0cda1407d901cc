// magcal log: what a PX4 ULog or ArduPilot DataFlash log holds (topics or messages, instances,
// counts, rates, time span, the magnetometer calibration parameters in use), and one topic
// instance as CSV (a Unix filter), so a user can see what magcal will read.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/csv_writer.h"
#include "magcal/io/flight_log.h"
#include "magcal/io/output_paths.h"

namespace magcal::cli {
namespace {

struct LogFlags {
  std::string input;
  std::string csv_topic;
  int instance = 0;
  bool all_params = false;
  std::string output = "-";
};

/// Parameters that say how the magnetometers are calibrated: PX4 CAL_MAG*, ArduPilot COMPASS_*.
bool IsMagParameter(const std::string& name) {
  return name.rfind("CAL_MAG", 0) == 0 || name.rfind("COMPASS_", 0) == 0;
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string Number(double v) {
  std::string s;
  io::AppendNumber(&s, v);
  return s;
}

void PrintSummary(const io::FlightLog& log, bool all_params) {
  std::uint64_t t0 = UINT64_MAX, t1 = 0;
  for (const auto& s : log.series) {
    for (std::uint64_t t : s.time_us) {
      if (t == 0) continue;  // a topic that never set its timestamp
      t0 = std::min(t0, t);
      t1 = std::max(t1, t);
    }
  }
  std::cout << log.name << ": " << (log.format == io::LogFormat::kULog ? "PX4 " : "ArduPilot ")
            << io::LogFormatName(log.format) << ", " << log.series.size()
            << (log.format == io::LogFormat::kULog ? " topic instances" : " message instances");
  if (t0 <= t1) {
    std::cout << ", " << Fixed(t0 * 1e-6, 3) << " .. " << Fixed(t1 * 1e-6, 3) << " s since boot ("
              << Fixed((t1 - t0) * 1e-6, 1) << " s)";
  }
  std::cout << "\n";
  const char* what = log.format == io::LogFormat::kULog ? "topic" : "message";
  std::printf("  %-36s %4s %9s %10s %12s %12s %7s\n", what, "inst", "messages", "rate (Hz)",
              "first (s)", "last (s)", "fields");
  for (const auto& s : log.series) {
    const double first = s.rows() ? s.time_us.front() * 1e-6 : 0.0;
    const double last = s.rows() ? s.time_us.back() * 1e-6 : 0.0;
    const double rate = (s.rows() > 1 && last > first) ? (s.rows() - 1) / (last - first) : 0.0;
    std::printf("  %-36s %4d %9zu %10s %12.3f %12.3f %7zu\n", s.name.c_str(), s.instance, s.rows(),
                rate > 0 ? Fixed(rate, rate < 10 ? 2 : 1).c_str() : "-", first, last,
                s.columns.size());
  }
  std::size_t shown = 0;
  for (const auto& [name, value] : log.parameters) {
    if (!all_params && !IsMagParameter(name)) continue;
    if (shown++ == 0) {
      std::cout << (all_params ? "parameters" : "magnetometer parameters (CAL_MAG*, COMPASS_*)")
                << " at the start of the log:\n";
    }
    std::cout << "  " << name << " = " << Number(value) << "\n";
  }
  if (shown == 0) std::cout << "no magnetometer parameters (CAL_MAG*, COMPASS_*) in the log\n";
  for (const auto& c : log.parameter_changes) {
    if (!all_params && !IsMagParameter(c.name)) continue;
    std::cout << "  changed at " << Fixed(c.time_us * 1e-6, 3) << " s: " << c.name << " = "
              << Number(c.value) << "\n";
  }
  if (!log.dropouts.empty()) {
    std::uint64_t lost = 0;
    for (const auto& d : log.dropouts) lost += d.duration_ms;
    std::cout << log.dropouts.size() << " dropouts, " << lost << " ms of data lost\n";
  }
  if (log.truncated) {
    std::cout << "the log is cut at byte " << log.truncated_at << " (last message dropped)\n";
  }
}

void WriteCsv(const io::FlightLog& log, const LogFlags& f) {
  const io::LogSeries* s = log.Find(f.csv_topic, f.instance);
  if (s == nullptr) {
    const std::vector<int> inst = log.Instances(f.csv_topic);
    std::string why =
        inst.empty()
            ? "the log has no topic or message '" + f.csv_topic + "' (`magcal log FILE` lists them)"
            : "'" + f.csv_topic + "' has no instance " + std::to_string(f.instance) + "; it has";
    for (int i : inst) why += " " + std::to_string(i);
    throw InputError(why, log.name, 0, "--csv");
  }
  io::AtomicOutputFile out(f.output);
  std::vector<std::string> names = {"time_us", "time_s"};
  names.insert(names.end(), s->columns.begin(), s->columns.end());
  out.Write(io::HeaderLine(names));
  std::string line;
  for (std::size_t r = 0; r < s->rows(); ++r) {
    line.clear();
    io::AppendNumber(&line, static_cast<double>(s->time_us[r]));
    line += ',';
    io::AppendNumber(&line, s->time_us[r] * 1e-6);
    for (const auto& col : s->values) {
      line += ',';
      io::AppendNumber(&line, col[r]);
    }
    line += '\n';
    out.Write(line);
  }
  out.Commit();
}

int Run(const LogFlags& f) {
  io::CheckOutputPaths({f.output}, {f.input});
  const io::FlightLog log = io::ReadFlightLog(f.input);
  for (const auto& w : log.warnings) std::cerr << "magcal: warning: " << w << "\n";
  if (!f.csv_topic.empty()) {
    WriteCsv(log, f);
  } else {
    PrintSummary(log, f.all_params);
  }
  return kExitOk;
}

}  // namespace

void AddLogCommand(CLI::App& app) {
  auto f = std::make_shared<LogFlags>();
  CLI::App* cmd = app.add_subcommand(
      "log",
      "What a PX4 ULog (.ulg) or ArduPilot DataFlash (.bin) log holds: topics or messages, "
      "instances, counts, rates, time span and the magnetometer parameters in use; or one topic "
      "as CSV (--csv). The format is detected from the content, whatever the file is called");
  cmd->add_option("log", f->input, "the flight log")->required();
  cmd->add_option("--csv", f->csv_topic,
                  "write this topic (ULog) or message (DataFlash) as CSV: time_us, time_s (since "
                  "boot) and every numeric field");
  cmd->add_option("--instance", f->instance,
                  "with --csv: the instance (multi id / I field; "
                  "default 0)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--all-params", f->all_params, "list every parameter, not only CAL_MAG*/COMPASS_*");
  cmd->add_option("-o,--output", f->output, "with --csv: output file (default: stdout)");
  cmd->callback([f] {
    if (f->output != "-" && f->csv_topic.empty()) {
      throw CLI::ValidationError("-o", "only with --csv (the summary goes to stdout)");
    }
    const int code = Run(*f);
    if (code != kExitOk) throw CLI::RuntimeError(code);
  });
}

}  // namespace magcal::cli
