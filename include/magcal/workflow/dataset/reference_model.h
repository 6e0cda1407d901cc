#pragma once
// Reference magnitudes from a geomagnetic model (IGRF, WMM, or a coefficient file) at positions
// given as CSV columns (geodetic or ECEF, units from the names or --position-units) or
// propagated from a TLE with SGP4 (refused when the data lie too far from the TLE's epoch).

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "magcal/io/time_column.h"

namespace magcal::workflow {

/// Which columns hold the position, in which frame and units.
struct PositionColumns {
  enum class Kind {
    kGeodetic,  ///< latitude, longitude, height above WGS84
    kEcef,      ///< ECEF x, y, z
  };
  Kind kind = Kind::kGeodetic;
  std::array<int, 3> index{-1, -1, -1};
  std::array<std::string, 3> names;
  double deg_per_angle_unit = 1.0;  ///< latitude/longitude unit in degrees (rad: 57.3; degE7: 1e-7)
  double km_per_length_unit = 1.0;  ///< height or ECEF unit in km (m: 0.001; ft: 0.0003048)
  std::string angle_unit = "deg";   ///< canonical symbols, recorded in the calibration file
  std::string length_unit = "km";
  bool angle_unit_explicit = false;  ///< the angle unit was given by --position-units
  /// The units as --position-units would give them: "deg,km" (geodetic) or "km" (ECEF).
  std::string UnitsText() const;
};

/// The position columns: `requested` (three names; latitude-like first name = geodetic, else
/// ECEF) or, if empty, the first present of lat,lon,alt (also latitude/longitude/height and
/// unit-suffixed forms: lat_deg, alt_m, "alt [ft]"), ecef_x,ecef_y,ecef_z, x,y,z with a length
/// unit. Units from the names; `units` ("" or e.g. "deg,m", "m", "rad,km") overrides and must
/// not contradict them. Latitude and longitude without a unit are degrees; a height or ECEF
/// coordinate without one is refused (metres and kilometres are both common). Throws InputError.
PositionColumns FindPositionColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& units, const std::string& source);

/// Converts positions read from `columns` (3×N in their units) to degrees and km and refuses
/// implausible ones, naming the likely unit: latitude beyond ±90°; every latitude and longitude
/// within ±π/2, ±π (radians read as degrees, unless the unit was explicit); degE7 read as
/// degrees; a geodetic height below −12 km or above 10⁵ km; an ECEF radius outside
/// 6300 … 10⁵ km (metres read as km); a height above 100 km that does not move like an orbit
/// (metres read as km). `unix_s` (N or empty) feeds the last check.
Eigen::Matrix3Xd CheckedPositions(const PositionColumns& columns,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& values,
                                  const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                  const std::string& source);

/// How a TLE is chosen and how far from its epoch it may be used.
struct TleOptions {
  std::string file;
  std::string satellite;  ///< name or catalogue number; "" = the only set (or refuse)
  /// Warn when a sample lies more than this many days from the epoch (SGP4 errors grow by
  /// kilometres per day).
  double warn_days = 3.0;
  /// Refuse beyond this many days (0 = never refuse).
  double max_days = 14.0;
};

/// Days between the TLE epoch and the farthest of `unix_s`; throws InputError beyond
/// options.max_days (naming --tle-max-age), appends a warning beyond warn_days.
double CheckTleAge(double epoch_unix_s, const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                   const TleOptions& options, std::vector<std::string>* warnings);

/// |B| (nT) of `model` ("igrf", "wmm", or a coefficient file) at each sample: positions from
/// the TLE (SGP4 at each time) if `tle.file` is not empty, else from `positions_deg_km` (3×N, as
/// CheckedPositions returns them, in the frame of `kind`). Throws InputError for bad input.
Eigen::VectorXd ReferenceMagnitudes(const std::string& model, const TleOptions& tle,
                                    PositionColumns::Kind kind,
                                    const Eigen::Ref<const Eigen::Matrix3Xd>& positions_deg_km,
                                    const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                    const std::string& source, std::vector<std::string>* warnings);

/// Refuses times that cannot be the UTC a field model needs: numeric times without an offset
/// whose first sample lies before 1990 (time since boot, or a relative clock), or dates more
/// than a year outside the model's validity [valid_from, valid_to] (e.g. microseconds read as
/// seconds). The message names the likely unit and the flags that fix it.
void CheckModelTimes(const io::TimeBase& base, const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                     double valid_from_year, double valid_to_year, const std::string& model_name,
                     const std::string& source);

}  // namespace magcal::workflow
