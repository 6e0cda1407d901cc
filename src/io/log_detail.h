#pragma once
// Shared by the flight-log readers (not installed): little-endian loads, errors naming the byte
// offset, and the table builder keyed by (name, instance).

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <type_traits>
#include <utility>

#include "magcal/core/error.h"
#include "magcal/io/flight_log.h"

namespace magcal::io::detail {

/// Loads a little-endian T from `p` (the caller has checked that sizeof(T) bytes remain).
template <typename T>
T Load(const std::uint8_t* p) {
  static_assert(std::is_trivially_copyable_v<T>);
  T v;
  std::memcpy(&v, p, sizeof(T));  // the targets magcal supports are little-endian
  return v;
}

/// "NAME: byte OFFSET: MESSAGE" as an InputError.
inline InputError OffsetError(const std::string& name, std::uint64_t offset,
                              const std::string& message) {
  return InputError("byte " + std::to_string(offset) + ": " + message, name);
}

/// Collects rows per (name, instance); Finish() moves the tables, sorted, into a FlightLog.
class SeriesTable {
 public:
  /// The series for (name, instance), created with `columns` (and `units`, or all "") if new.
  LogSeries& Get(const std::string& name, int instance, const std::vector<std::string>& columns,
                 const std::vector<std::string>& units = {}) {
    auto [it, fresh] = series_.try_emplace({name, instance});
    if (fresh) {
      it->second.name = name;
      it->second.instance = instance;
      it->second.columns = columns;
      it->second.units =
          units.size() == columns.size() ? units : std::vector<std::string>(columns.size());
      it->second.values.resize(columns.size());
    } else if (it->second.columns != columns) {
      // Rows of another layout would be written past (or beside) this series' columns.
      throw InputError("message " + name + " appears with two different layouts (" +
                       std::to_string(it->second.columns.size()) + " and " +
                       std::to_string(columns.size()) + " columns): the log is corrupt");
    }
    return it->second;
  }
  void Finish(FlightLog& log) {
    for (auto& [key, s] : series_) log.series.push_back(std::move(s));
    series_.clear();
  }

 private:
  std::map<std::pair<std::string, int>, LogSeries> series_;
};

/// Printable form of a string taken from a file: control bytes become '?'.
inline std::string Printable(const std::uint8_t* p, std::size_t n) {
  std::string s(reinterpret_cast<const char*>(p), n);
  const auto end = s.find('\0');
  if (end != std::string::npos) s.resize(end);
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return s;
}

}  // namespace magcal::io::detail
