#include "magcal/io/columns.h"

#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/units.h"

namespace magcal::io {
namespace {
std::string HeaderList(const std::vector<std::string>& header) {
  std::string s;
  for (const auto& h : header) s += (s.empty() ? "" : ",") + h;
  return s;
}
}  // namespace

const std::vector<std::array<std::string, 3>>& DefaultFieldColumnNames() {
  static const std::vector<std::array<std::string, 3>> kNames = {
      {"bx", "by", "bz"},       {"mag_x", "mag_y", "mag_z"}, {"b_x", "b_y", "b_z"},
      {"magx", "magy", "magz"}, {"mx", "my", "mz"},          {"x", "y", "z"}};
  return kNames;
}

const std::vector<std::string>& DefaultTimeColumnNames() {
  static const std::vector<std::string> kNames = {
      "unix_s",  "time_s", "time",      "t",           "timestamp",   "time_utc",
      "utc",     "datetime", "date",    "time_us",     "time_ms",     "timeus",
      "timems",  "time_usec", "time_boot_ms", "timestamp_us"};
  return kNames;
}

std::string TimeColumnNamesText() {
  std::string s;
  for (const auto& n : DefaultTimeColumnNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

int FindName(const std::vector<std::string>& header, const std::string& name) {
  const std::string want = NormalizeName(name);
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (NormalizeName(header[i]) == want) return static_cast<int>(i);
  }
  return -1;
}

int FindChannelColumn(const std::vector<std::string>& header, const std::string& name) {
  const int exact = FindName(header, name);
  if (exact >= 0) return exact;
  const ColumnUnit want = SplitColumnUnit(name);
  if (want.unit || !want.unit_text.empty()) return -1;
  int found = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const ColumnUnit c = SplitColumnUnit(header[i]);
    if (!c.unit || c.base != want.base) continue;
    if (found >= 0) return -1;
    found = static_cast<int>(i);
  }
  return found;
}

std::array<int, 3> FindFieldColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& source) {
  std::array<int, 3> idx{-1, -1, -1};
  if (!requested.empty()) {
    if (requested.size() != 3) {
      throw InputError(
          "expected three field columns (x,y,z), got " + std::to_string(requested.size()),
          "--field-columns");
    }
    for (int k = 0; k < 3; ++k) {
      idx[k] = FindName(header, requested[k]);
      if (idx[k] < 0) {
        throw InputError("missing column '" + requested[k] + "' (field " + "xyz"[k] +
                             " axis); the header has: " + HeaderList(header),
                         source, 0, requested[k]);
      }
    }
    return idx;
  }
  // Compare with unit suffixes stripped, so bx_uT matches bx.
  std::vector<std::string> bases;
  bases.reserve(header.size());
  for (const auto& h : header) bases.push_back(StripUnitSuffix(h));
  for (const auto& triple : DefaultFieldColumnNames()) {
    bool all = true;
    for (int k = 0; k < 3 && all; ++k) {
      idx[k] = -1;
      for (std::size_t i = 0; i < bases.size(); ++i) {
        if (bases[i] == triple[k]) {
          idx[k] = static_cast<int>(i);
          break;
        }
      }
      all = idx[k] >= 0;
    }
    if (all) return idx;
  }
  throw InputError(
      "missing field columns: none of bx,by,bz / mag_x,mag_y,mag_z / b_x,b_y,b_z / "
      "magx,magy,magz / mx,my,mz / x,y,z (optionally with a unit such as _nT or "
      "\" [uT]\") is in the header (" +
          HeaderList(header) + "); name them with --field-columns",
      source);
}

int FindTimeColumn(const std::vector<std::string>& header, const std::string& requested,
                   const std::string& source) {
  if (!requested.empty()) {
    const int i = FindName(header, requested);
    if (i < 0) {
      throw InputError(
          "missing column '" + requested + "' (time); the header has: " + HeaderList(header),
          source, 0, requested);
    }
    return i;
  }
  for (const auto& n : DefaultTimeColumnNames()) {
    const int i = FindName(header, n);
    if (i >= 0) return i;
  }
  return -1;
}

}  // namespace magcal::io
