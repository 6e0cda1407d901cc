#pragma once
// Checks that a fit is physically plausible, beyond what the estimator can know: scale factors
// near 1 (a magnetometer's are within a few per cent; far from 1 means the field or the
// reference is in the wrong unit or place), a residual small against |B| (else the reference
// cannot be right), and telemetry channels that vary enough for their S terms to be told from
// the bias. Findings are added to each level's diagnostics; an error makes the level refused.

#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/partial_sums.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// The documented thresholds (docs/estimation.md, "Plausibility").
namespace plausibility_thresholds {
/// A scale factor (a, b, c; for an unknown reference, b/a and c/a) outside [1/kScaleWarn,
/// kScaleWarn]: warning; outside [1/kScaleError, kScaleError]: error.
constexpr double kScaleWarn = 1.25;
constexpr double kScaleError = 2.0;
/// RMSE after calibration as a fraction of the RMS reference |B|: warning above
/// kResidualWarn, error above kResidualError (no sensor calibrated against a right reference
/// keeps 15 % of |B| as residual).
constexpr double kResidualWarn = 0.03;
constexpr double kResidualError = 0.15;
/// Channel excitation, std/RMS of the channel over the samples (1 for zero-mean signals, 0 for
/// a constant; the correlation of an S term with the bias is sqrt(1 - x^2)). Below
/// kExcitationError: error (S and bias cannot be separated: correlation above 0.9987); below
/// kExcitationWarn with no S component significant at kSignificance sigma: warning.
constexpr double kExcitationError = 0.05;
constexpr double kExcitationWarn = 0.2;
constexpr double kSignificance = 3.0;
/// An unknown constant reference (ground data) estimated outside the geomagnetic field at the
/// Earth's surface, about 22..67 µT (IGRF), with a margin: error.
constexpr double kSurfaceFieldMin_nT = 20000.0;
constexpr double kSurfaceFieldMax_nT = 70000.0;
}  // namespace plausibility_thresholds

/// What the checks need of the data: the RMS reference |B| (nT; 0 without a reference) and each
/// channel's mean, standard deviation and RMS over the samples (own units). From the samples,
/// or from a kData pass of the partial sums (magcal.dask): the same numbers to rounding.
struct DataSpread {
  double reference_rms_nT = 0.0;
  Eigen::VectorXd channel_mean, channel_sd, channel_rms;
  static DataSpread Of(const DatasetView& data);
  static DataSpread Of(const PartialSums& data_pass);
};

/// Adds the plausibility diagnostics to every usable level of `levels` fitted on data of
/// `spread` (read as `meta` says), and marks a level with a new error refused
/// (FitStatus::kRefused).
/// `earth_field`: the data are expected in the Earth's field (DatasetOptions::check_units); off,
/// an unknown constant |B| is not checked against the surface range (lab, shielded rooms).
void AddPlausibilityDiagnostics(const DataSpread& spread, const CalibrationMetadata& meta,
                                std::vector<FitResult>* levels, bool earth_field = true);

}  // namespace magcal::workflow
