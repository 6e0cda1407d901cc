// Reference field vectors in the attitude's frame (see attitude_reference.h).
#include "magcal/workflow/dataset/attitude_reference.h"

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/geo/wgs84.h"
#include "magcal/orbit/frames.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"
#include "magcal/orbit/track.h"

namespace magcal::workflow {
namespace {

/// ECEF positions (km) of the samples: the TLE's, geodetic converted, or ECEF as given.
Eigen::Matrix3Xd EcefPositions(const TleOptions& tle, PositionColumns::Kind kind,
                               const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                               const Eigen::VectorXd& t, std::vector<std::string>* warnings) {
  if (!tle.file.empty()) {
    const std::vector<orbit::Tle> sets = orbit::ReadTleFile(tle.file);
    const orbit::Tle& chosen = orbit::SelectTle(sets, tle.satellite, tle.file);
    CheckTleAge(chosen.epoch_unix_s, t, tle, warnings);
    return orbit::PositionsEcefKm(orbit::Sgp4(chosen), t);
  }
  if (kind == PositionColumns::Kind::kEcef) return positions;
  Eigen::Matrix3Xd r(3, positions.cols());
  for (Eigen::Index i = 0; i < positions.cols(); ++i) {
    geo::Geodetic p;
    p.lat_rad = positions(0, i) * kRadPerDeg;
    p.lon_rad = positions(1, i) * kRadPerDeg;
    p.height_km = positions(2, i);
    r.col(i) = geo::GeodeticToEcef(p);
  }
  return r;
}

}  // namespace

AttitudeFrame ParseAttitudeFrame(std::string_view name) {
  if (name == "ned") return AttitudeFrame::kNed;
  if (name == "ecef") return AttitudeFrame::kEcef;
  if (name == "teme") return AttitudeFrame::kTeme;
  if (name == "eci" || name == "j2000" || name == "gcrf" || name == "icrf" || name == "eme2000") {
    throw InputError("attitude frame '" + std::string(name) +
                     "': magcal's inertial frame is TEME (SGP4); J2000/GCRF differ from it by "
                     "precession and nutation (about 0.35 deg by 2026), more than the "
                     "misalignment to be found. Convert the attitude to teme or ecef first");
  }
  throw InputError("attitude frame '" + std::string(name) + "': expected ned, ecef or teme");
}

std::string_view ToString(AttitudeFrame frame) {
  switch (frame) {
    case AttitudeFrame::kNed:
      return "ned";
    case AttitudeFrame::kEcef:
      return "ecef";
    case AttitudeFrame::kTeme:
      return "teme";
  }
  return "?";
}

Eigen::Matrix3Xd ReferenceVectors(const std::string& model, const TleOptions& tle,
                                  PositionColumns::Kind kind,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& positions,
                                  const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                  AttitudeFrame frame, const std::string& source,
                                  std::vector<std::string>* warnings) {
  if (unix_s.size() == 0) {
    throw InputError("a field model needs the time of each sample (a time column)", source);
  }
  const field::MagneticModel m = field::MagneticModel::BuiltinOrFile(model);
  const Eigen::VectorXd t = unix_s;
  const Eigen::Matrix3Xd r = EcefPositions(tle, kind, positions, t, warnings);
  Eigen::VectorXd year(t.size());
  for (Eigen::Index i = 0; i < t.size(); ++i) year[i] = DecimalYearFromUnix(t[i]);
  Eigen::Matrix3Xd b = m.FieldEcefMany(year, r);
  for (Eigen::Index i = 0; i < b.cols(); ++i) {
    if (frame == AttitudeFrame::kNed) {
      const geo::Geodetic g = geo::EcefToGeodetic(r.col(i));
      b.col(i) = geo::EcefFromNed(g.lat_rad, g.lon_rad).transpose() * b.col(i);
    } else if (frame == AttitudeFrame::kTeme) {
      b.col(i) = orbit::EcefFromTeme(JulianDateFromUnix(t[i])).transpose() * b.col(i);
    }
  }
  return b;
}

}  // namespace magcal::workflow
