#include "magcal/io/flight_log.h"

#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "magcal/core/error.h"
#include "magcal/io/dataflash.h"
#include "magcal/io/ulog.h"

namespace magcal::io {

const char* LogFormatName(LogFormat format) {
  switch (format) {
    case LogFormat::kULog:
      return "ULog";
    case LogFormat::kDataFlash:
      return "DataFlash";
    case LogFormat::kUnknown:
      break;
  }
  return "unknown";
}

LogFormat DetectLogFormat(std::span<const std::uint8_t> head) {
  if (IsULog(head)) return LogFormat::kULog;
  if (IsDataFlash(head)) return LogFormat::kDataFlash;
  return LogFormat::kUnknown;
}

LogFormat DetectLogFile(const std::string& path) {
  if (path.empty() || path == "-") return LogFormat::kUnknown;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return LogFormat::kUnknown;
  std::ifstream in(path, std::ios::binary);
  std::uint8_t head[8] = {};
  in.read(reinterpret_cast<char*>(head), sizeof(head));
  return DetectLogFormat(
      std::span<const std::uint8_t>(head, static_cast<std::size_t>(in.gcount())));
}

int LogSeries::Column(std::string_view column) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == column) return static_cast<int>(i);
  }
  return -1;
}

const LogSeries* FlightLog::Find(std::string_view series_name, int instance) const {
  for (const auto& s : series) {
    if (s.name == series_name && s.instance == instance) return &s;
  }
  return nullptr;
}

std::vector<int> FlightLog::Instances(std::string_view series_name) const {
  std::vector<int> out;
  for (const auto& s : series) {
    if (s.name == series_name) out.push_back(s.instance);
  }
  std::sort(out.begin(), out.end());
  return out;
}

FlightLog ParseFlightLog(std::span<const std::uint8_t> bytes, const std::string& name) {
  switch (DetectLogFormat(bytes)) {
    case LogFormat::kULog:
      return ParseULog(bytes, name);
    case LogFormat::kDataFlash:
      return ParseDataFlash(bytes, name);
    case LogFormat::kUnknown:
      break;
  }
  throw InputError(
      "not a flight log: neither the ULog magic \"ULog\\x01\\x12\\x35\" nor a DataFlash header "
      "(0xA3 0x95, then FMT)",
      name);
}

FlightLog ReadFlightLog(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open the file", path);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError("read error", path);
  return ParseFlightLog(bytes, path);
}

}  // namespace magcal::io
