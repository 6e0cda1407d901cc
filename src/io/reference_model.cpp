#include "magcal/io/reference_model.h"

#include "magcal/core/error.h"
#include "magcal/io/columns.h"
#include "magcal/io/dataset_reader.h"

namespace magcal::io {

PositionColumns FindPositionColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& source) {
  PositionColumns pc;
  auto try_names = [&](const std::array<std::string, 3>& names, PositionColumns::Kind kind,
                       bool required) {
    for (int k = 0; k < 3; ++k) {
      pc.index[k] = FindName(header, names[k]);
      if (pc.index[k] < 0) {
        if (required) {
          throw InputError("missing position column '" + names[k] + "'", source, 0, names[k]);
        }
        return false;
      }
      pc.names[k] = header[static_cast<std::size_t>(pc.index[k])];
    }
    pc.kind = kind;
    return true;
  };
  if (!requested.empty()) {
    if (requested.size() != 3) {
      throw InputError("expected three position columns", "--position-columns");
    }
    const bool geodetic = requested[0].rfind("lat", 0) == 0;
    try_names({requested[0], requested[1], requested[2]},
              geodetic ? PositionColumns::Kind::kGeodetic : PositionColumns::Kind::kEcef, true);
    return pc;
  }
  if (try_names({"lat_deg", "lon_deg", "alt_km"}, PositionColumns::Kind::kGeodetic, false))
    return pc;
  if (try_names({"ecef_x_km", "ecef_y_km", "ecef_z_km"}, PositionColumns::Kind::kEcef, false)) {
    return pc;
  }
  if (try_names({"x_km", "y_km", "z_km"}, PositionColumns::Kind::kEcef, false)) return pc;
  if (try_names({"r_ecef_x_km", "r_ecef_y_km", "r_ecef_z_km"}, PositionColumns::Kind::kEcef,
                false)) {
    return pc;
  }
  throw InputError(
      "no position columns for the field model: expected lat_deg,lon_deg,alt_km "
      "(geodetic) or ecef_x_km,ecef_y_km,ecef_z_km (ECEF), or name them with "
      "--position-columns, or give --tle",
      source);
}

#if !defined(MAGCAL_IO_HAS_FIELD)
bool HasFieldModelSupport() { return false; }
bool HasTleSupport() { return false; }

Eigen::VectorXd ReferenceMagnitudes(const std::string& model, const std::string& tle_file,
                                    const PositionColumns*,
                                    const Eigen::Ref<const Eigen::Matrix3Xd>&,
                                    const Eigen::Ref<const Eigen::VectorXd>&,
                                    const std::string& source) {
  (void)tle_file;
  throw InputError("--ref-model " + model +
                       ": this build of magcal has no geomagnetic field module; use --ref-column, "
                       "--ref-constant or --ref-unknown",
                   source);
}
#endif

}  // namespace magcal::io
