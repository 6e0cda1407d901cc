#include "magcal/field/reference.h"

#include "magcal/core/error.h"
#include "magcal/core/time.h"

namespace magcal::field {
namespace {

Eigen::VectorXd Years(const MagneticModel& model, const Eigen::VectorXd& unix_s,
                      const ReferenceOptions& options, ReferenceSummary* summary) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("invalid ReferenceOptions: " + why);
  ReferenceSummary s;
  s.num_samples = unix_s.size();
  Eigen::VectorXd years(unix_s.size());
  for (Eigen::Index i = 0; i < unix_s.size(); ++i) {
    if (!std::isfinite(unix_s[i])) {
      throw InputError("sample " + std::to_string(i) + ": the time is not finite", {}, 0, "time");
    }
    years[i] = DecimalYearFromUnix(unix_s[i]);
    if (!model.IsValidAt(years[i])) {
      if (s.num_outside_validity == 0) s.first_outside_validity = i;
      ++s.num_outside_validity;
      model.CheckDate(years[i], options.dates,
                      "sample " + std::to_string(i) + " (" + FormatIso8601Utc(unix_s[i], 0) + ")");
    }
  }
  if (summary != nullptr) *summary = s;
  return years;
}

}  // namespace

bool ReferenceOptions::IsValid(std::string* why) const {
  if (dates != DatePolicy::kError && dates != DatePolicy::kAllow) {
    if (why != nullptr) *why = "unknown date policy";
    return false;
  }
  return true;
}

Eigen::VectorXd FieldMagnitudeAlong(const MagneticModel& model, const Eigen::VectorXd& unix_s,
                                    const Eigen::Matrix3Xd& r_ecef_km,
                                    const ReferenceOptions& options, ReferenceSummary* summary) {
  if (unix_s.size() != r_ecef_km.cols()) {
    throw InputError("FieldMagnitudeAlong: " + std::to_string(unix_s.size()) + " times for " +
                     std::to_string(r_ecef_km.cols()) + " positions");
  }
  const Eigen::VectorXd years = Years(model, unix_s, options, summary);
  return model.FieldEcefMany(years, r_ecef_km).colwise().norm().transpose();
}

Eigen::VectorXd FieldMagnitudeAlongGeodetic(
    const MagneticModel& model, const Eigen::VectorXd& unix_s, const Eigen::VectorXd& lat_rad,
    const Eigen::VectorXd& lon_rad, const Eigen::VectorXd& height_km,
    const ReferenceOptions& options, ReferenceSummary* summary) {
  const Eigen::Index n = unix_s.size();
  if (lat_rad.size() != n || lon_rad.size() != n || height_km.size() != n) {
    throw InputError(
        "FieldMagnitudeAlongGeodetic: the time, latitude, longitude and height "
        "arrays differ in size");
  }
  const Eigen::VectorXd years = Years(model, unix_s, options, summary);
  return model.FieldNedMany(years, lat_rad, lon_rad, height_km).colwise().norm().transpose();
}

}  // namespace magcal::field
