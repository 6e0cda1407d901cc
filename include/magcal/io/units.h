#pragma once
// Magnetic-field units of CSV columns and the checks that catch a wrong one.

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
/// The unit a column name's suffix declares ("bx_uT", "mag_x_nT", "b_x_G", "bx_counts"), or none.
std::optional<FieldUnit> UnitFromColumnName(std::string_view column);
/// The column name without a recognised unit suffix ("bx_uT" -> "bx").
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

}  // namespace magcal::io
