#include "magcal/workflow/reference_model.h"

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/reference.h"
#include "magcal/io/columns.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"
#include "magcal/orbit/track.h"
#include "magcal/workflow/dataset_reader.h"

namespace magcal::workflow {

PositionColumns FindPositionColumns(const std::vector<std::string>& header,
                                    const std::vector<std::string>& requested,
                                    const std::string& source) {
  PositionColumns pc;
  auto try_names = [&](const std::array<std::string, 3>& names, PositionColumns::Kind kind,
                       bool required) {
    for (int k = 0; k < 3; ++k) {
      pc.index[k] = io::FindName(header, names[k]);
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

Eigen::VectorXd ReferenceMagnitudes(const std::string& model, const std::string& tle_file,
                                    const PositionColumns* columns,
                                    const Eigen::Ref<const Eigen::Matrix3Xd>& values,
                                    const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                    const std::string& source) {
  if (unix_s.size() == 0) {
    throw InputError("a field model needs the time of each sample (a time column)", source);
  }
  const field::MagneticModel m = field::MagneticModel::BuiltinOrFile(model);
  const Eigen::VectorXd t = unix_s;
  if (!tle_file.empty()) {
    const std::vector<orbit::Tle> sets = orbit::ReadTleFile(tle_file);
    const orbit::Sgp4 sgp4(orbit::SelectTle(sets, "", tle_file));
    const Eigen::Matrix3Xd r = orbit::PositionsEcefKm(sgp4, t);
    return field::FieldMagnitudeAlong(m, t, r);
  }
  if (!columns) throw InputError("internal: no position columns", source);
  if (columns->kind == PositionColumns::Kind::kGeodetic) {
    constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
    const Eigen::VectorXd lat = values.row(0).transpose() * kDegToRad;
    const Eigen::VectorXd lon = values.row(1).transpose() * kDegToRad;
    const Eigen::VectorXd h = values.row(2).transpose();
    for (Eigen::Index i = 0; i < lat.size(); ++i) {
      if (std::abs(lat[i]) > 3.14159265358979323846 / 2) {
        throw InputError("sample " + std::to_string(i + 1) + ": latitude out of [-90, 90] deg",
                         source, 0, columns->names[0]);
      }
    }
    return field::FieldMagnitudeAlongGeodetic(m, t, lat, lon, h);
  }
  const Eigen::Matrix3Xd r = values;
  return field::FieldMagnitudeAlong(m, t, r);
}

}  // namespace magcal::workflow
