#pragma once
// Units of CSV columns: the one vocabulary of every unit a column name or a flag may carry
// (field, length, time, angle, current, ...), the field units and the checks that catch a wrong one.

#include <optional>
#include <string>
#include <string_view>

namespace magcal::io {

enum class FieldUnit {
  kNanotesla,   ///< nT
  kMicrotesla,  ///< µT (written "uT" or "µT"), 1000 nT
  kMilligauss,  ///< mG, 100 nT
  kGauss,       ///< G, 100000 nT
  kCounts,      ///< raw counts; the scale (nT per count) is given by the user
};

/// "nT", "uT", "mG", "G", "counts".
std::string_view ToString(FieldUnit unit);
/// Parses "nT", "uT", "µT", "mG", "G", "gauss", "counts" (case-insensitive except that "mG" and
/// "G" are told apart by the leading m). Throws InputError (context = the flag or file) otherwise.
FieldUnit ParseFieldUnit(std::string_view text, const std::string& context = "--units");
/// The field unit a column name declares ("bx_uT", "mag_x_nT", "b_x_G", "bx_counts",
/// "MAG_X [uT]", "mag_x (uT)"), or none.
std::optional<FieldUnit> UnitFromColumnName(std::string_view column);
/// The column name, normalised, without a field unit ("bx_uT" -> "bx", "MAG_X [uT]" -> "mag_x").
std::string StripUnitSuffix(std::string_view column);
/// nT per unit (1, 1000, 100, 100000); for kCounts the given `counts_scale_nT`.
double NanoteslaPerUnit(FieldUnit unit, double counts_scale_nT = 0.0);

/// Range of the median field magnitude (nT) accepted as plausible by CheckFieldMagnitude:
/// from a tenth of the weakest geomagnetic field at the surface (~22 µT) in a low orbit
/// (1000 nT) up to a sensor saturated by a strong hard-iron bias inside a vehicle (5 G).
inline constexpr double kPlausibleMinFieldNT = 1.0e3;
inline constexpr double kPlausibleMaxFieldNT = 5.0e5;

/// Throws InputError if a median magnitude of `median_magnitude` (in `unit`) is implausible for
/// a magnetometer near the Earth, naming the unit the data most likely is in, e.g. "median |B| is
/// 0.45 nT: this is almost certainly gauss (45000 nT); pass --units G".
void CheckFieldMagnitude(double median_magnitude, FieldUnit unit, double counts_scale_nT,
                         const std::string& source);

/// Range of the median reference magnitude (nT) accepted by CheckReferenceMagnitude. The
/// geomagnetic field is 22..67 µT at the surface and 15..50 µT in low Earth orbit; a reference
/// outside 1..100 µT is almost always a unit error (a µT column read as nT gives ~50 nT).
/// Data from high orbits or shielded rooms turn the check off (--no-unit-check).
inline constexpr double kPlausibleMinReferenceNT = 1.0e3;
inline constexpr double kPlausibleMaxReferenceNT = 1.0e5;

/// Throws InputError if the median reference magnitude `median_nT` (as read, in nT) lies
/// outside [kPlausibleMinReferenceNT, kPlausibleMaxReferenceNT]. `what` names the reference
/// ("the reference column 'bref'", "--ref-constant"), `how_to_fix` the way to give its unit
/// ("name the column with its unit, e.g. bref_uT"); the message names the unit in which the
/// numbers are an Earth-like field (10..100 µT).
void CheckReferenceMagnitude(double median_nT, const std::string& what,
                             const std::string& how_to_fix, const std::string& source);


// ---- The unit vocabulary of every column: one table (units.cpp) ------------------------------

/// What a unit measures. Each quantity has a base unit the table converts to.
enum class Quantity {
  kField,        ///< magnetic field; base nT
  kLength,       ///< base km
  kTime,         ///< base s
  kAngle,        ///< base deg
  kCurrent,      ///< base A
  kVoltage,      ///< base V
  kTemperature,  ///< base degC (only Celsius-scaled units: no offsets)
  kFraction,     ///< dimensionless ratio; base 1 (throttle 0..1); "%" is 0.01
  kPower,        ///< base W
};
std::string_view ToString(Quantity quantity);  ///< "field", "length", "time", ...

/// One entry of the vocabulary.
struct UnitInfo {
  std::string_view symbol;  ///< canonical spelling written to files: "nT", "km", "us", "mA", ...
  Quantity quantity = Quantity::kField;
  double to_base = 1.0;  ///< base units per unit (mA: 0.001 A; ft: 0.0003048 km; us: 1e-6 s)
};

/// The entry a spelling names ("mA", "milliamp", "µs", "usec", "degE7", "%", ...), or none.
/// Case matters only where it tells units apart (mG milligauss / G gauss); otherwise ignored.
std::optional<UnitInfo> LookupUnit(std::string_view spelling);
/// LookupUnit, restricted to `quantity`; throws InputError (context = the flag) naming the
/// accepted spellings of that quantity otherwise.
UnitInfo ParseUnit(std::string_view spelling, Quantity quantity, const std::string& context);
/// The canonical symbols of a quantity, for messages ("m, km, ft, mm").
std::string UnitSymbols(Quantity quantity);

/// A column name split into its base name and the unit it declares, as ground software and
/// autopilot logs write them: "bx_uT", "MAG_X [uT]", "mag_x (uT)", "alt_m", "i_bat[mA]",
/// "TimeUS" (ArduPilot), "time_usec" (MAVLink). `base` is normalised (NormalizeName) without the
/// unit; `unit` is empty when the name declares none (an unknown bracketed unit is kept in
/// `unit_text` and leaves `unit` empty).
struct ColumnUnit {
  std::string base;
  std::optional<UnitInfo> unit;
  std::string unit_text;  ///< the unit as written ("" if none)
};
ColumnUnit SplitColumnUnit(std::string_view column);

/// The unit of a telemetry channel: `requested` ("" = from the column name) as the canonical
/// symbol ("A", "mA", "V", "degC", "%", ...). A name without a unit and no request gives ""
/// (unknown); a bracketed unit the vocabulary lacks is kept as written ("rpm"). Throws
/// InputError for a requested spelling the vocabulary lacks, or one that contradicts the name.
std::string ResolveChannelUnit(std::string_view column, const std::string& requested,
                               const std::string& source);

}  // namespace magcal::io
