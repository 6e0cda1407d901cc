#pragma once
// The reference field as a vector in the frame an attitude refers to, for the attitude-aided
// vector calibration: IGRF/WMM at the samples' positions (columns or a TLE through SGP4),
// rotated from ECEF to the local geodetic NED frame (a drone's EKF attitude) or to TEME (SGP4's
// inertial frame), or left in ECEF.
#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/workflow/dataset/reference_model.h"

namespace magcal::workflow {

/// The frame the attitude quaternions rotate the body into.
enum class AttitudeFrame {
  kNed,   ///< local geodetic north-east-down at each sample's position (PX4, ArduPilot)
  kEcef,  ///< Earth-fixed
  kTeme,  ///< true equator, mean equinox (SGP4's inertial frame; GMST IAU-82 to ECEF)
};
/// "ned", "ecef", "teme". Refuses "eci", "j2000", "gcrf", "icrf" naming the reason: those
/// differ from TEME by precession and nutation (about 0.35° by 2026), more than the
/// misalignment the fit is meant to find; convert such attitudes to TEME or ECEF first.
AttitudeFrame ParseAttitudeFrame(std::string_view name);
std::string_view ToString(AttitudeFrame frame);

/// B (3×N, nT) of `model` at each sample in `frame`; positions as ReferenceMagnitudes takes
/// them (the TLE if `tle.file` is given, else `positions_deg_km` of `kind`). Throws InputError.
Eigen::Matrix3Xd ReferenceVectors(const std::string& model, const TleOptions& tle,
                                  PositionColumns::Kind kind,
                                  const Eigen::Ref<const Eigen::Matrix3Xd>& positions_deg_km,
                                  const Eigen::Ref<const Eigen::VectorXd>& unix_s,
                                  AttitudeFrame frame, const std::string& source,
                                  std::vector<std::string>* warnings);

}  // namespace magcal::workflow
