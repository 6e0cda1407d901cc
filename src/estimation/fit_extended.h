#pragma once
// The in-memory fit of the extended model (see FitOptions: prior, hold, fixed, model terms).
// Internal to magcal_estimation.
#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

/// True if `options` use anything beyond the plain model of a level (a prior, held groups,
/// fixed parameters or a model term).
bool UsesExtendedModel(const FitOptions& options);

/// True if `options` switch on a model term (time shift, temperature scale): the fits that need
/// the data in memory. A prior, held groups and fixed parameters alone go through the sums.
bool UsesModelTerms(const FitOptions& options);

/// Fits `options` (with a model term) to the selected samples of `data` (same result fields as
/// the plain fit, plus the terms'); throws InputError for options the data cannot support (see
/// MakePlan).
FitResult FitExtended(const DatasetView& data, const FitOptions& options,
                      const SampleSelection& selection);

}  // namespace magcal::estimation_detail
