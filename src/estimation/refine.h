#pragma once
// Levenberg–Marquardt refinement of the magnitude residual over the free parameters of a
// Problem, and the robust σ of the residuals. Internal to magcal_estimation.

#include <Eigen/Core>

#include "levenberg_marquardt.h"
#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/estimation/calibrate.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

/// Samples used for the robust σ (MAD) of the residuals and for the direction coverage: a
/// deterministic stride subsample (1 % precision on σ; the 72 coverage cells need far fewer).
constexpr Eigen::Index kRobustSigmaSamples = 20000;

/// Robust σ = 1.4826·MAD of the residuals (nT) on a deterministic subsample of the selection.
double RobustSigma(const SensorModel& model, double reference_nT, const DatasetView& data,
                   const SampleSelection& sel, bool unknown_reference, const TermSetup& terms = {},
                   const TermValues& values = {});

/// The refinement's result: x = the extended vector (terms.h) at the solution, its normal
/// equations, the summary and the trial steps rejected as inadmissible (a reflected axis, ...).
using LmOutcome = LmRun<Eigen::VectorXd, NormalEquations>;

/// Levenberg–Marquardt (levenberg_marquardt.h) over the free parameters of `problem`, from the
/// extended vector `ext0` (terms.h; its size is that of ExtLayout, or 9 + 3K + 1 without terms).
LmOutcome Refine(const Problem& problem, const Eigen::VectorXd& ext0, const FitOptions& opt);

}  // namespace magcal::estimation_detail
