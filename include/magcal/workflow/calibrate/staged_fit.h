#pragma once
// Staged calibration (`magcal calibrate --prior cal.json --fix GROUPS|NAME[=VALUE]`): a prior
// calibration (e.g. a ground calibration) supplies the values of the parameters a fit holds, so
// that flight data fit only what they can see (the S terms of the currents), as ArduPilot's
// compassmot and PX4's power compensation do.

#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// The --fix items, each a comma list of group names (scale, angles, shape, bias, channels or s)
/// and parameter names with an optional value ("bias_x_nT=120", "rho_rad").
struct FixRequest {
  ParameterGroups hold;
  std::vector<FixedParameter> fixed;
};
/// Parses the items; throws InputError for a malformed value ("rho_rad=abc").
FixRequest ParseFixItems(const std::vector<std::string>& items);

/// Every name a fixed parameter may take for data with `channels`: the sensor-model parameters
/// (SensorModel::ParameterNames) and the model terms (tau_s, k_x_per_degC, ...).
std::vector<std::string> FixableParameterNames(const std::vector<std::string>& channels);
/// The fixed names of `request` that are not in FixableParameterNames(channels), in order.
std::vector<std::string> UnknownFixedNames(const FixRequest& request,
                                           const std::vector<std::string>& channels);

/// A prior calibration's selected level with its S columns mapped to the data's channels by
/// name: an exact name first, else the same base name with another unit ("i_bat [mA]" and
/// "i_bat_A"), S converted between the two units (nT per mA = nT per A / 1000).
struct AlignedPrior {
  SensorModel model;
  std::vector<std::string> dropped;       ///< prior channels the data lack
  std::vector<std::string> not_in_prior;  ///< data channels the prior lacks (S = 0)
  std::vector<std::string> warnings;      ///< units that could not be checked, ...
  /// Per data channel: the prior's channel index it took S from (−1: none) and the factor
  /// applied (S per data unit / S per prior unit).
  std::vector<int> prior_channel;
  std::vector<double> unit_factor;
};
/// Throws InputError (naming `source`) when a matched pair's units measure different
/// quantities (A against V) or the prior has no usable level.
AlignedPrior AlignPrior(const CalibrationFile& prior, const std::vector<std::string>& channels,
                        const std::vector<std::string>& channel_units, const std::string& source);

/// `covariance` over the prior's packed parameters (9 + 3K_prior) mapped as AlignPrior mapped
/// the model: the shape and bias entries as they are, the S entries of matched channels moved
/// to the data's order and scaled by the unit factor, zero rows and columns for channels the
/// prior lacks. Throws InputError if the covariance has the wrong size.
Eigen::MatrixXd AlignPriorCovariance(const Eigen::MatrixXd& covariance,
                                     const AlignedPrior& aligned);

/// What the staged fit holds, for the fit options and the calibration file.
struct StagedFit {
  StagedFitRecord record;             ///< goes into CalibrationMetadata::staged
  std::vector<std::string> warnings;  ///< one sentence each, for the user
};
/// Sets `fit`'s prior, hold and fixed from the prior calibration file `prior_file` ("" = none)
/// and `request`, for data with the telemetry `channels` and `channel_units` (the loaded
/// metadata's). Warns about dropped channels, channels the prior lacks where S is held, a prior
/// fitted with an unknown constant reference whose scale is held, and a prior nothing takes values
/// from. Throws InputError for an unreadable prior (naming the file).
StagedFit PrepareStagedFit(const std::string& prior_file, const FixRequest& request,
                           const std::vector<std::string>& channels,
                           const std::vector<std::string>& channel_units, FitOptions* fit);
/// As above with the prior given in memory (nullptr: none), named `prior_name` in warnings and
/// in the record (whose prior_sha256 is left empty).
StagedFit PrepareStagedFit(const CalibrationFile* prior, const std::string& prior_name,
                           const FixRequest& request, const std::vector<std::string>& channels,
                           const std::vector<std::string>& channel_units, FitOptions* fit);

}  // namespace magcal::workflow
