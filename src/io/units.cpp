#include "magcal/io/units.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/text.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
namespace {

std::optional<FieldUnit> FieldUnitOfSymbol(std::string_view symbol) {
  if (symbol == "nT") return FieldUnit::kNanotesla;
  if (symbol == "uT") return FieldUnit::kMicrotesla;
  if (symbol == "mG") return FieldUnit::kMilligauss;
  if (symbol == "G") return FieldUnit::kGauss;
  if (symbol == "counts") return FieldUnit::kCounts;
  return std::nullopt;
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

namespace {
std::optional<FieldUnit> UnitFromSuffix(std::string_view s) {
  const auto u = LookupUnit(s);
  if (!u || u->quantity != Quantity::kField) return std::nullopt;
  return FieldUnitOfSymbol(u->symbol);
}
}  // namespace

FieldUnit ParseFieldUnit(std::string_view text, const std::string& context) {
  if (auto u = UnitFromSuffix(text)) return *u;
  throw InputError(
      "unknown field unit '" + std::string(text) + "': expected nT, uT (µT), mG, G or counts",
      context);
}

std::optional<FieldUnit> UnitFromColumnName(std::string_view column) {
  const ColumnUnit cu = SplitColumnUnit(column);
  if (!cu.unit || cu.unit->quantity != Quantity::kField) return std::nullopt;
  return FieldUnitOfSymbol(cu.unit->symbol);
}

std::string StripUnitSuffix(std::string_view column) {
  const ColumnUnit cu = SplitColumnUnit(column);
  if (!cu.unit || cu.unit->quantity != Quantity::kField) return NormalizeName(column);
  return cu.base;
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

namespace {

/// The name of the field unit in which `magnitude` (given in `unit`) is an Earth-like field
/// (10..100 µT), or none.
std::optional<FieldUnit> EarthLikeUnit(double magnitude, FieldUnit unit) {
  const FieldUnit candidates[] = {FieldUnit::kNanotesla, FieldUnit::kMicrotesla,
                                  FieldUnit::kMilligauss, FieldUnit::kGauss};
  for (FieldUnit c : candidates) {
    if (c == unit) continue;
    const double v = magnitude * NanoteslaPerUnit(c);
    if (v >= 1.0e4 && v <= 1.0e5) return c;
  }
  return std::nullopt;
}

const char* LongName(FieldUnit unit) {
  switch (unit) {
    case FieldUnit::kNanotesla:
      return "nanotesla";
    case FieldUnit::kMicrotesla:
      return "microtesla";
    case FieldUnit::kMilligauss:
      return "milligauss";
    case FieldUnit::kGauss:
      return "gauss";
    case FieldUnit::kCounts:
      return "counts";
  }
  return "";
}

}  // namespace

void CheckReferenceMagnitude(double median_nT, const std::string& what,
                             const std::string& how_to_fix, const std::string& source) {
  if (std::isfinite(median_nT) && median_nT >= kPlausibleMinReferenceNT &&
      median_nT <= kPlausibleMaxReferenceNT) {
    return;
  }
  std::string msg = "implausible reference magnitude: the median of " + what + " is " +
                    FormatSignificant(median_nT, 4) + " nT, outside the geomagnetic " +
                    FormatSignificant(kPlausibleMinReferenceNT, 4) + ".." +
                    FormatSignificant(kPlausibleMaxReferenceNT, 4) + " nT";
  if (auto c = EarthLikeUnit(median_nT, FieldUnit::kNanotesla)) {
    msg += ": this is almost certainly " + std::string(LongName(*c)) + " (" +
           FormatSignificant(median_nT * NanoteslaPerUnit(*c), 4) + " nT)";
  }
  throw InputError(msg + "; " + how_to_fix, source);
}

void CheckFieldMagnitude(double median_magnitude, FieldUnit unit, double counts_scale_nT,
                         const std::string& source) {
  const double median_nT = median_magnitude * NanoteslaPerUnit(unit, counts_scale_nT);
  if (std::isfinite(median_nT) && median_nT >= kPlausibleMinFieldNT &&
      median_nT <= kPlausibleMaxFieldNT) {
    return;
  }
  std::string msg = "implausible field magnitude: the median |B| is " +
                    FormatSignificant(median_magnitude, 4) + " " + std::string(ToString(unit)) +
                    " (" + FormatSignificant(median_nT, 4) + " nT), outside " +
                    FormatSignificant(kPlausibleMinFieldNT, 4) + ".." +
                    FormatSignificant(kPlausibleMaxFieldNT, 4) + " nT";
  // Name the unit in which the numbers look like the Earth's field (10..100 µT).
  if (auto c = EarthLikeUnit(median_magnitude, unit)) {
    msg += ": this is almost certainly " + std::string(LongName(*c)) + " (" +
           FormatSignificant(median_magnitude * NanoteslaPerUnit(*c), 4) + " nT); pass --units " +
           std::string(ToString(*c));
    throw InputError(msg, source);
  }
  msg += ": check --units (nT, uT, mG, G, or counts with --counts-scale)";
  throw InputError(msg, source);
}

// ---- The vocabulary ----------------------------------------------------------------------------

namespace {

struct Spelling {
  std::string_view text;
  bool case_sensitive;
  UnitInfo info;
};

// Every unit a column name or a flag may carry. Canonical symbol first for each unit.
constexpr Spelling kVocabulary[] = {
    // Magnetic field (base nT). mG / G are told apart by case; "g" alone is gauss.
    {"nT", false, {"nT", Quantity::kField, 1.0}},
    {"nanotesla", false, {"nT", Quantity::kField, 1.0}},
    {"uT", false, {"uT", Quantity::kField, 1e3}},
    {"\xc2\xb5T", false, {"uT", Quantity::kField, 1e3}},
    {"\xce\xbcT", false, {"uT", Quantity::kField, 1e3}},
    {"microtesla", false, {"uT", Quantity::kField, 1e3}},
    {"mG", true, {"mG", Quantity::kField, 1e2}},
    {"mg", true, {"mG", Quantity::kField, 1e2}},
    {"milligauss", false, {"mG", Quantity::kField, 1e2}},
    {"mGauss", false, {"mG", Quantity::kField, 1e2}},
    {"G", true, {"G", Quantity::kField, 1e5}},
    {"g", true, {"G", Quantity::kField, 1e5}},
    {"gauss", false, {"G", Quantity::kField, 1e5}},
    // Raw counts: to_base 0, the scale (nT per count) is the user's.
    {"counts", false, {"counts", Quantity::kField, 0.0}},
    {"count", false, {"counts", Quantity::kField, 0.0}},
    {"raw", false, {"counts", Quantity::kField, 0.0}},
    {"lsb", false, {"counts", Quantity::kField, 0.0}},
    // Length (base km).
    {"km", false, {"km", Quantity::kLength, 1.0}},
    {"m", false, {"m", Quantity::kLength, 1e-3}},
    {"metre", false, {"m", Quantity::kLength, 1e-3}},
    {"meter", false, {"m", Quantity::kLength, 1e-3}},
    {"mm", false, {"mm", Quantity::kLength, 1e-6}},
    {"ft", false, {"ft", Quantity::kLength, 0.3048e-3}},
    {"feet", false, {"ft", Quantity::kLength, 0.3048e-3}},
    // Time (base s).
    {"s", false, {"s", Quantity::kTime, 1.0}},
    {"sec", false, {"s", Quantity::kTime, 1.0}},
    {"ms", false, {"ms", Quantity::kTime, 1e-3}},
    {"msec", false, {"ms", Quantity::kTime, 1e-3}},
    {"us", false, {"us", Quantity::kTime, 1e-6}},
    {"\xc2\xb5s", false, {"us", Quantity::kTime, 1e-6}},
    {"usec", false, {"us", Quantity::kTime, 1e-6}},
    {"ns", false, {"ns", Quantity::kTime, 1e-9}},
    // Angle (base deg). degE7: the integer 1e-7 degrees of PX4 and MAVLink GPS messages.
    {"deg", false, {"deg", Quantity::kAngle, 1.0}},
    {"degrees", false, {"deg", Quantity::kAngle, 1.0}},
    {"rad", false, {"rad", Quantity::kAngle, kDegPerRad}},
    {"degE7", false, {"degE7", Quantity::kAngle, 1e-7}},
    // Electric current (base A).
    {"A", true, {"A", Quantity::kCurrent, 1.0}},
    {"amp", false, {"A", Quantity::kCurrent, 1.0}},
    {"amps", false, {"A", Quantity::kCurrent, 1.0}},
    {"mA", false, {"mA", Quantity::kCurrent, 1e-3}},
    {"cA", false, {"cA", Quantity::kCurrent, 1e-2}},
    {"kA", false, {"kA", Quantity::kCurrent, 1e3}},
    // Voltage (base V).
    {"V", true, {"V", Quantity::kVoltage, 1.0}},
    {"volt", false, {"V", Quantity::kVoltage, 1.0}},
    {"mV", false, {"mV", Quantity::kVoltage, 1e-3}},
    // Temperature (base degC).
    {"degC", false, {"degC", Quantity::kTemperature, 1.0}},
    {"\xc2\xb0"
     "C",
     false,
     {"degC", Quantity::kTemperature, 1.0}},
    {"celsius", false, {"degC", Quantity::kTemperature, 1.0}},
    // Dimensionless fractions (base 1: throttle 0..1).
    {"1", false, {"1", Quantity::kFraction, 1.0}},
    {"frac", false, {"1", Quantity::kFraction, 1.0}},
    {"fraction", false, {"1", Quantity::kFraction, 1.0}},
    {"%", false, {"%", Quantity::kFraction, 1e-2}},
    {"pct", false, {"%", Quantity::kFraction, 1e-2}},
    {"percent", false, {"%", Quantity::kFraction, 1e-2}},
    // Power (base W).
    {"W", true, {"W", Quantity::kPower, 1.0}},
    {"mW", false, {"mW", Quantity::kPower, 1e-3}},
};

bool EqualNoCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

}  // namespace

std::string_view ToString(Quantity q) {
  switch (q) {
    case Quantity::kField:
      return "field";
    case Quantity::kLength:
      return "length";
    case Quantity::kTime:
      return "time";
    case Quantity::kAngle:
      return "angle";
    case Quantity::kCurrent:
      return "current";
    case Quantity::kVoltage:
      return "voltage";
    case Quantity::kTemperature:
      return "temperature";
    case Quantity::kFraction:
      return "fraction";
    case Quantity::kPower:
      return "power";
  }
  return "unknown";
}

std::optional<UnitInfo> LookupUnit(std::string_view spelling) {
  spelling = TrimBlanks(spelling);
  if (spelling.empty()) return std::nullopt;
  for (const Spelling& s : kVocabulary) {  // exact (case-sensitive) matches first
    if (s.text == spelling) return s.info;
  }
  for (const Spelling& s : kVocabulary) {
    if (!s.case_sensitive && EqualNoCase(s.text, spelling)) return s.info;
  }
  return std::nullopt;
}

std::string UnitSymbols(Quantity quantity) {
  std::vector<std::string_view> seen;
  std::string out;
  for (const Spelling& s : kVocabulary) {
    if (s.info.quantity != quantity) continue;
    if (std::find(seen.begin(), seen.end(), s.info.symbol) != seen.end()) continue;
    seen.push_back(s.info.symbol);
    out += (out.empty() ? "" : ", ") + std::string(s.info.symbol);
  }
  return out;
}

UnitInfo ParseUnit(std::string_view spelling, Quantity quantity, const std::string& context) {
  const auto u = LookupUnit(spelling);
  if (u && u->quantity == quantity) return *u;
  throw InputError("'" + std::string(spelling) + "' is not a unit of " +
                       std::string(ToString(quantity)) + ": expected one of " +
                       UnitSymbols(quantity),
                   context);
}

ColumnUnit SplitColumnUnit(std::string_view column) {
  ColumnUnit out;
  std::string_view s = TrimBlanks(column);
  // "NAME [unit]" / "NAME (unit)" / "NAME[unit]".
  if (!s.empty() && (s.back() == ']' || s.back() == ')')) {
    const char open = s.back() == ']' ? '[' : '(';
    const std::size_t at = s.rfind(open);
    if (at != std::string_view::npos && at > 0) {
      out.unit_text = std::string(TrimBlanks(s.substr(at + 1, s.size() - at - 2)));
      out.unit = LookupUnit(out.unit_text);
      std::string_view base = TrimBlanks(s.substr(0, at));
      while (!base.empty() && (base.back() == '_' || base.back() == ' ')) base.remove_suffix(1);
      out.base = NormalizeName(base);
      return out;
    }
  }
  // "NAME_unit".
  const std::size_t us = s.rfind('_');
  if (us != std::string_view::npos && us > 0 && us + 1 < s.size()) {
    if (auto u = LookupUnit(s.substr(us + 1))) {
      out.unit = u;
      out.unit_text = std::string(s.substr(us + 1));
      out.base = NormalizeName(s.substr(0, us));
      return out;
    }
  }
  // ArduPilot's "TimeUS" / "TimeMS": a unit glued to the name in capitals.
  const std::string n = NormalizeName(s);
  for (std::string_view glued : {"us", "ms"}) {
    if (n.size() > 2 && n.compare(n.size() - 2, 2, glued) == 0 && s.size() > 2 &&
        s[s.size() - 2] >= 'A' && s[s.size() - 2] <= 'Z' && s[s.size() - 3] >= 'a' &&
        s[s.size() - 3] <= 'z') {
      out.unit = LookupUnit(glued);
      out.unit_text = std::string(s.substr(s.size() - 2));
      out.base = n.substr(0, n.size() - 2);
      return out;
    }
  }
  out.base = n;
  return out;
}

std::string ResolveChannelUnit(std::string_view column, const std::string& requested,
                               const std::string& source) {
  const ColumnUnit cu = SplitColumnUnit(column);
  std::string from_name;
  if (cu.unit && cu.unit->quantity != Quantity::kField) {
    from_name = std::string(cu.unit->symbol);
  } else if (!cu.unit && !cu.unit_text.empty()) {
    from_name = cu.unit_text;  // bracketed, not in the vocabulary: kept as written
  }
  if (requested.empty()) return from_name;
  const auto u = LookupUnit(requested);
  if (!u || u->quantity == Quantity::kField) {
    throw InputError("unknown channel unit '" + requested + "' for '" + std::string(column) +
                         "': expected a current (" + UnitSymbols(Quantity::kCurrent) +
                         "), voltage (" + UnitSymbols(Quantity::kVoltage) + "), temperature (" +
                         UnitSymbols(Quantity::kTemperature) + "), fraction (" +
                         UnitSymbols(Quantity::kFraction) + ") or power (" +
                         UnitSymbols(Quantity::kPower) + ")",
                     "--aux-units");
  }
  if (!from_name.empty() && from_name != u->symbol) {
    throw InputError("contradictory channel units: the column name '" + std::string(column) +
                         "' says " + from_name + " but --aux-units says " + requested +
                         "; drop the unit from --aux-units or rename the column",
                     source);
  }
  return std::string(u->symbol);
}

}  // namespace magcal::io
