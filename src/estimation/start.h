#pragma once
// The start of the refinement: the closed-form solve, adapted to what the fit holds (a prior's
// shape, S or bias) and profiled over the time shift τ when that term is on. Internal to
// magcal_estimation.

#include <Eigen/Core>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "parameters.h"

namespace magcal::estimation_detail {

/// The extended start vector (terms.h layout). Diagnostics about the start go to
/// `res->diagnostics`, the τ profile (if any) to res->time_shift_profile_*.
/// - Nothing held and no terms: exactly ClosedFormOnSelection at the level.
/// - Channels held: y − S_held·u is fitted without S. Shape held: A_held·y is fitted with M = I
///   and mapped back (b = T_held·b', S = T_held·S'). Held values then overwrite the rest.
/// - Time shift: the closed form is solved on the channels shifted to each τ of a grid over
///   [−max, max]; the τ of least RMS magnitude residual (refined by a parabola through its
///   neighbours) and its solve start the refinement.
Eigen::VectorXd MakeStart(const DatasetView& data, const FitOptions& opt,
                          const SampleSelection& sel, const ParameterPlan& plan,
                          double mean_raw_norm, FitResult* res);

}  // namespace magcal::estimation_detail
