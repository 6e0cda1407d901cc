#pragma once
// Diagnostics of a calibration: the documented thresholds and the measurements
// behind them. Calibrate() runs all of them; they are public so reports and tests can show the
// numbers. A check at "error" severity makes Calibrate return FitStatus::kRefused.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {

/// Thresholds of the checks (see docs/estimation.md for the reasoning behind each).
namespace diagnostic_thresholds {
/// Coverage: fraction of the 72 equal-area sky cells (6 bands equal in sin(latitude) × 12 sectors
/// of 30° longitude) that the calibrated field direction visits. Below: warning.
constexpr double kCoverageCellFractionWarn = 0.15;
/// Coverage: smallest eigenvalue of the centred direction scatter (1/N)Σ(n − n̄)(n − n̄)ᵀ of the
/// calibrated field direction n (1/3 for a uniform sphere; 0 for a small arc, for directions in
/// one plane through n̄, or for a cone about one axis, where n·e never changes along some axis e
/// and the bias along e cannot be told from the field). Below: error (the data cannot separate
/// scale and bias along that axis); below kCoverageEigenWarn: warning.
constexpr double kCoverageEigenError = 0.02;
constexpr double kCoverageEigenWarn = 0.08;
/// Channel excitation: standard deviation of a channel divided by its RMS (1 for a zero-mean
/// signal, 0 for a constant). At or below: the channel cannot be told from the bias (error, for
/// the full model).
constexpr double kChannelExcitationError = 1e-6;
/// Collinear channels: |Pearson correlation| of two channels. Above kCollinearError: error (their
/// S columns cannot be separated); above kCollinearWarn: warning.
constexpr double kCollinearError = 0.999;
constexpr double kCollinearWarn = 0.99;
/// Conditioning: condition number of the normal matrix after scaling it to unit diagonal.
constexpr double kConditionWarn = 1e8;
constexpr double kConditionError = 1e12;
/// Too few samples: error below the number of unknowns (of the refinement or of the linear
/// start, whichever is larger); warning below kSamplesPerParameterWarn per free parameter.
constexpr double kSamplesPerParameterWarn = 10.0;
/// No improvement: warning if rmse_after > this fraction of rmse_before.
constexpr double kNoImprovementRatio = 0.98;
/// Outliers: warning (not info) if more than this fraction of the samples are outliers.
constexpr double kOutlierFractionWarn = 0.01;
/// Scale factors: a fitted scale (a, b or c) above this or below its inverse is a warning. A
/// magnetometer read in the right unit has scale errors of a few percent; a factor of 2 means the
/// reference magnitude or the field unit is wrong (a fit against a wrong reference "succeeds" by
/// scaling the sensor).
constexpr double kScaleFactorWarn = 2.0;
/// Unmodelled time shift: |t| of the score test of τ at the final model, Σr·g / (σ·sqrt(Σg²))
/// with g = ∂r/∂τ = w'ᵀ·S·u̇ (u̇ the channels' time derivative). Above: warning.
constexpr double kTimeShiftScoreWarn = 5.0;
/// Unmodelled temperature scale: χ² (3 degrees of freedom) of the score test of k at the final
/// model for a temperature-like channel θ, g_j = −w_j·z_j·(θ − θ̄). Above: warning.
constexpr double kTemperatureScoreWarn = 30.0;
}  // namespace diagnostic_thresholds

/// How well the calibrated field directions cover the sphere.
struct DirectionCoverage {
  double cell_fraction = 0.0;   ///< fraction of the 72 equal-area cells visited
  double min_eigenvalue = 0.0;  ///< smallest eigenvalue of the centred scatter (0 … 1/3)
  Eigen::Vector3d least_covered_axis = Eigen::Vector3d::Zero();  ///< its eigenvector
};

/// Coverage of the directions of model.Correct(raw_i, u_i) over all samples of `data`.
DirectionCoverage ComputeDirectionCoverage(const SensorModel& model, const DatasetView& data);

/// Equal-area cell (0 … 71) of a unit direction (see kCoverageCellFractionWarn).
int CoverageCell(const Eigen::Vector3d& unit_direction);

}  // namespace magcal
