#include "magcal/io/units.h"

#include <cmath>
#include <sstream>

#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
namespace {

std::optional<FieldUnit> UnitFromSuffix(std::string_view s) {
  // Exact spellings first so that "mG" (milligauss) and "G" stay distinct from each other.
  if (s == "mG" || s == "mg" || s == "milligauss") return FieldUnit::kMilligauss;
  if (s == "G" || s == "g" || s == "gauss" || s == "Gauss") return FieldUnit::kGauss;
  const std::string n = NormalizeName(s);
  if (n == "nt" || n == "nanotesla") return FieldUnit::kNanotesla;
  if (n == "ut" || n == "\xc2\xb5t" || n == "\xce\xbct" || n == "microtesla") {
    return FieldUnit::kMicrotesla;
  }
  if (n == "\xc2\xb5T" || s == "\xc2\xb5T" || s == "\xce\xbcT") return FieldUnit::kMicrotesla;
  if (n == "counts" || n == "count" || n == "raw" || n == "lsb") return FieldUnit::kCounts;
  return std::nullopt;
}

std::string Format(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

std::string_view ToString(FieldUnit unit) {
  switch (unit) {
    case FieldUnit::kNanotesla:
      return "nT";
    case FieldUnit::kMicrotesla:
      return "uT";
    case FieldUnit::kMilligauss:
      return "mG";
    case FieldUnit::kGauss:
      return "G";
    case FieldUnit::kCounts:
      return "counts";
  }
  return "nT";
}

FieldUnit ParseFieldUnit(std::string_view text, const std::string& context) {
  if (auto u = UnitFromSuffix(text)) return *u;
  throw InputError(
      "unknown field unit '" + std::string(text) + "': expected nT, uT (µT), mG, G or counts",
      context);
}

std::optional<FieldUnit> UnitFromColumnName(std::string_view column) {
  const std::size_t us = column.rfind('_');
  if (us == std::string_view::npos || us + 1 >= column.size()) return std::nullopt;
  std::string_view suffix = column.substr(us + 1);
  while (!suffix.empty() && (suffix.back() == ' ' || suffix.back() == '\t'))
    suffix.remove_suffix(1);
  return UnitFromSuffix(suffix);
}

std::string StripUnitSuffix(std::string_view column) {
  if (!UnitFromColumnName(column)) return NormalizeName(column);
  return NormalizeName(column.substr(0, column.rfind('_')));
}

double NanoteslaPerUnit(FieldUnit unit, double counts_scale_nT) {
  switch (unit) {
    case FieldUnit::kNanotesla:
      return 1.0;
    case FieldUnit::kMicrotesla:
      return 1.0e3;
    case FieldUnit::kMilligauss:
      return 1.0e2;
    case FieldUnit::kGauss:
      return 1.0e5;
    case FieldUnit::kCounts:
      return counts_scale_nT;
  }
  return 1.0;
}

void CheckFieldMagnitude(double median_magnitude, FieldUnit unit, double counts_scale_nT,
                         const std::string& source) {
  const double median_nT = median_magnitude * NanoteslaPerUnit(unit, counts_scale_nT);
  if (std::isfinite(median_nT) && median_nT >= kPlausibleMinFieldNT &&
      median_nT <= kPlausibleMaxFieldNT) {
    return;
  }
  std::string msg = "implausible field magnitude: the median |B| is " + Format(median_magnitude) +
                    " " + std::string(ToString(unit)) + " (" + Format(median_nT) +
                    " nT), outside " + Format(kPlausibleMinFieldNT) + ".." +
                    Format(kPlausibleMaxFieldNT) + " nT";
  // Name the unit in which the numbers look like the Earth's field (10..100 µT).
  const FieldUnit candidates[] = {FieldUnit::kNanotesla, FieldUnit::kMicrotesla,
                                  FieldUnit::kMilligauss, FieldUnit::kGauss};
  for (FieldUnit c : candidates) {
    if (c == unit) continue;
    const double v = median_magnitude * NanoteslaPerUnit(c);
    if (v >= 1.0e4 && v <= 1.0e5) {
      msg += ": this is almost certainly " +
             std::string(c == FieldUnit::kNanotesla    ? "nanotesla"
                         : c == FieldUnit::kMicrotesla ? "microtesla"
                         : c == FieldUnit::kMilligauss ? "milligauss"
                                                       : "gauss") +
             " (" + Format(v) + " nT); pass --units " + std::string(ToString(c));
      throw InputError(msg, source);
    }
  }
  msg += ": check --units (nT, uT, mG, G, or counts with --counts-scale)";
  throw InputError(msg, source);
}

}  // namespace magcal::io
