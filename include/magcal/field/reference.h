#pragma once
// The reference field magnitude R(t) = |B| along a trajectory, for calibration and simulation.

#include <Eigen/Core>
#include <string>

#include "magcal/field/magnetic_model.h"

namespace magcal::field {

/// Options of the along-track evaluation.
struct ReferenceOptions {
  /// Samples whose date is outside the model's validity: kError (default, a calibration against
  /// an extrapolated model is not trustworthy) throws InputError naming the first such sample;
  /// kAllow evaluates them and counts them in the summary.
  DatePolicy dates = DatePolicy::kError;
  bool IsValid(std::string* why = nullptr) const;
};

/// What the along-track evaluation saw.
struct ReferenceSummary {
  Eigen::Index num_samples = 0;
  Eigen::Index num_outside_validity = 0;     ///< samples whose date is outside the validity
  Eigen::Index first_outside_validity = -1;  ///< index of the first such sample, -1 if none
};

/// |B| (nT) at each sample: times in Unix UTC seconds (converted with
/// magcal::DecimalYearFromUnix), positions in ECEF (3xN, km). Throws InputError for sizes that
/// disagree, an impossible position or a non-finite value (naming the sample), and for dates
/// outside the validity unless options.dates is kAllow.
Eigen::VectorXd FieldMagnitudeAlong(const MagneticModel& model, const Eigen::VectorXd& unix_s,
                                    const Eigen::Matrix3Xd& r_ecef_km,
                                    const ReferenceOptions& options = {},
                                    ReferenceSummary* summary = nullptr);

/// As above with WGS84 geodetic positions: latitude and longitude (rad), height (km).
Eigen::VectorXd FieldMagnitudeAlongGeodetic(
    const MagneticModel& model, const Eigen::VectorXd& unix_s, const Eigen::VectorXd& lat_rad,
    const Eigen::VectorXd& lon_rad, const Eigen::VectorXd& height_km,
    const ReferenceOptions& options = {}, ReferenceSummary* summary = nullptr);

}  // namespace magcal::field
