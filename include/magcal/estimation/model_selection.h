#pragma once
// Choosing among fitted model levels, and the attitude-accuracy figure a magnitude RMSE implies.

#include <vector>

#include "magcal/estimation/calibrate.h"

namespace magcal {

/// True if a fit can be recommended: it converged (or stopped at the iteration limit) and has no
/// error diagnostic.
bool IsUsableFit(const FitResult& fit);

/// Index of the level to recommend: the lowest BIC (Schwarz 1978) among the usable fits; -1 if
/// none is usable.
int SelectBestLevel(const std::vector<FitResult>& levels);

/// The angle a magnitude error of `rmse_nT` subtends at a field of `field_nT` (both nT, > 0):
/// rmse/|B| rad, returned in degrees; NaN for a non-positive field. This bounds the direction
/// error only as far as the error is isotropic: a magnitude fit cannot see a rotation of the
/// sensor frame, so the corrected vectors may be off the body frame by a fixed misalignment that
/// this figure does not include.
double AngularAccuracyDeg(double rmse_nT, double field_nT);

}  // namespace magcal
