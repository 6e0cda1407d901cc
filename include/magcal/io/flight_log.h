#pragma once
// A flight log as tables: what the PX4 ULog and ArduPilot DataFlash readers produce. Bytes to
// tables only: which topic holds the magnetometer, and what its fields mean, is decided by the
// application layer (the dataset reader), not here.

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace magcal::io {

enum class LogFormat { kUnknown, kULog, kDataFlash };

/// "ULog", "DataFlash" or "unknown".
const char* LogFormatName(LogFormat format);

/// The format the first bytes of a file announce: the ULog magic "ULog" 0x01 0x12 0x35, or the
/// DataFlash message header 0xA3 0x95 followed by a FMT message (type 128). Whatever the name.
LogFormat DetectLogFormat(std::span<const std::uint8_t> head);

/// DetectLogFormat on the first bytes of `path`; kUnknown if the file cannot be read ("-" and
/// FIFOs are not looked at: a stream is never a log here).
LogFormat DetectLogFile(const std::string& path);

/// One topic instance (ULog) or message instance (DataFlash) as named numeric columns.
struct LogSeries {
  std::string name;  ///< ULog topic ("sensor_mag") or DataFlash message name ("MAG")
  int instance = 0;  ///< ULog multi_id, DataFlash instance field (`I`); 0 if none
  std::vector<std::uint64_t> time_us;  ///< time since boot, µs (ULog `timestamp`,
                                       ///< DataFlash TimeUS, or TimeMS × 1000)
  std::vector<std::string> columns;    ///< field names: "x", "magnetometer_ga[0]", "esc[0].rpm"
  std::vector<std::string> units;      ///< per column: DataFlash FMTU/UNIT label, else ""
  std::vector<std::vector<double>> values;  ///< values[column][row], scaled types applied

  std::size_t rows() const { return time_us.size(); }
  /// Index of the column called `column`, or -1.
  int Column(std::string_view column) const;
};

/// A parameter value set during the log (after the values in effect at its start).
struct LogParameterChange {
  std::uint64_t time_us = 0;  ///< time since boot, µs (0 if the log does not say)
  std::string name;
  double value = 0.0;
};

/// A text message the vehicle logged (ULog 'L'/'C', DataFlash MSG).
struct LogText {
  std::uint64_t time_us = 0;
  int level = 0;  ///< ULog syslog level ('0'..'7' as 0..7); 6 (info) for DataFlash
  std::string text;
};

/// A gap in the log: ULog dropout ('O') or appended-data boundary.
struct LogDropout {
  std::uint64_t offset = 0;       ///< byte offset of the dropout message in the file
  std::uint32_t duration_ms = 0;  ///< data lost, ms
};

/// Everything a reader took from one log.
struct FlightLog {
  LogFormat format = LogFormat::kUnknown;
  std::string name;                                   ///< the file name (for messages)
  std::vector<LogSeries> series;                      ///< sorted by name then instance
  std::map<std::string, double> parameters;           ///< values at the start of the log
  std::map<std::string, double> default_parameters;   ///< ULog 'Q' defaults (system-wide)
  std::vector<LogParameterChange> parameter_changes;  ///< set later in the log
  std::map<std::string, std::string> info;  ///< ULog info ('I'/'M'), DataFlash firmware MSG
  std::vector<LogText> messages;
  std::vector<LogDropout> dropouts;
  bool truncated = false;          ///< the last message was cut (a log ended by power-off)
  std::uint64_t truncated_at = 0;  ///< byte offset of the cut message
  std::vector<std::string> warnings;

  /// The series `name` with `instance`, or nullptr.
  const LogSeries* Find(std::string_view name, int instance = 0) const;
  /// The instances of `name` present, ascending.
  std::vector<int> Instances(std::string_view name) const;
};

/// Reads a ULog or DataFlash file, detected by content. Throws InputError if the file cannot be
/// read, is neither format, or is corrupt (the message names the byte offset).
FlightLog ReadFlightLog(const std::string& path);

/// Parses a ULog or DataFlash image in memory; `name` is used in messages.
FlightLog ParseFlightLog(std::span<const std::uint8_t> bytes, const std::string& name);

}  // namespace magcal::io
