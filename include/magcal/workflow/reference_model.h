#pragma once
// Reference magnitudes from a geomagnetic model (IGRF, WMM, or a coefficient file) at positions
// given as CSV columns (geodetic or ECEF) or propagated from a TLE with SGP4.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace magcal::workflow {

/// Which columns hold the position, and in which frame.
struct PositionColumns {
  enum class Kind {
    kGeodetic,  ///< latitude (deg), longitude (deg), height above WGS84 (km)
    kEcef,      ///< ECEF x, y, z (km)
  };
  Kind kind = Kind::kGeodetic;
  std::array<int, 3> index{-1, -1, -1};
  std::array<std::string, 3> names;
};

/// The position columns: `requested` (three names; the kind follows from the names: lat/lon/alt
/// are geodetic, anything else ECEF km) or, if empty, the first present of lat_deg,lon_deg,alt_km;
/// ecef_x_km,ecef_y_km,ecef_z_km; x_km,y_km,z_km; r_ecef_x_km,... Throws InputError if none.
PositionColumns FindPositionColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& source);

/// |B| (nT) of `model` ("igrf", "wmm", or a coefficient file) at each sample: positions from
/// `tle_file` (SGP4 at each time) if not empty, else from `values` (3×N, in the units of
/// `columns`). `unix_s` holds the sample times. Throws InputError if this build lacks the field
/// (or orbit) module, or for bad input.
Eigen::VectorXd ReferenceMagnitudes(const std::string& model, const std::string& tle_file,
                                    const PositionColumns* columns,
                                    const Eigen::Ref<const Eigen::Matrix3Xd>& values,
                                    const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                    const std::string& source);

}  // namespace magcal::workflow
