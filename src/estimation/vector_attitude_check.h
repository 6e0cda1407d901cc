#pragma once
// The consistency check of the attitude-aided vector fit: the vector residual against the
// magnitude residual, and which reading of the quaternion columns would fit (the other order,
// the inverse direction). Internal to magcal_estimation.
#include <Eigen/Core>

#include "magcal/core/dataset.h"
#include "magcal/estimation/partial_sums.h"
#include "magcal/estimation/vector_calibration.h"

namespace magcal::estimation_detail {

/// Adds "attitude_mismatch" (error) or "attitude_noise" (warning) to `res` when the per-axis
/// vector RMS of `normal` (the sums at the solution) exceeds options.mismatch_ratio or
/// noise_ratio times the scalar fit's magnitude RMSE; the error names the convention (other
/// scalar position, inverse direction) whose Wahba fit of `corrected_nT` (the scalar-calibrated
/// field) is far better, if one is.
void DiagnoseAttitude(const Dataset& data, const AttitudeReference& attitude,
                      const FitResult& scalar, const Eigen::Matrix3Xd& corrected_nT,
                      const PartialSums& normal, const VectorFitOptions& options, FitResult* res);

}  // namespace magcal::estimation_detail
