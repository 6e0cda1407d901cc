#pragma once
// Diagnostics for the model terms: a score test for an unmodelled time shift (the residual
// correlated with the channels' time derivative) and one for an unmodelled temperature scale
// effect (the residual correlated with (θ − θ̄)·(field component)). Internal to
// magcal_estimation.

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "normal_equations.h"
#include "parameters.h"
#include "terms.h"

namespace magcal::estimation_detail {

/// The term set-up of a finished fit (as the fit's plan had it).
TermSetup TermSetupOf(const DatasetView& data, const FitOptions& options, const FitResult& fit);
/// The term values of a finished fit.
TermValues TermValuesOf(const FitResult& fit);

/// Appends "time_shift_suspected" / "temperature_scale_suspected" warnings to res->diagnostics
/// when the final residual is significantly correlated with the derivative a left-out term would
/// add (see docs/estimation.md for the statistic and thresholds).
void DiagnoseTerms(const DatasetView& data, const SampleSelection& sel, const FitOptions& opt,
                   const ParameterPlan& plan, FitResult* res);

}  // namespace magcal::estimation_detail
