#pragma once
// The closed-form (linear) start of the calibration.
//
// With M = AᵀA and c = bias + S·u, the constraint (y − c)ᵀM(y − c) = R² expands into
//
//     yᵀMy − 2yᵀ(Mb) − 2Σ_k u_k·yᵀ(MS)_k + bᵀMb + 2Σ_k u_k·(SᵀMb)_k + Σ_kl u_k u_l (SᵀMS)_kl = R²
//
// which is linear in θ = {M (6), Mb (3), MS (3K), bᵀMb (1), SᵀMb (K), SᵀMS (K(K+1)/2)}. We solve
// it by linear least squares with each equation divided by R² (so every sample counts the same
// whatever the field strength), after centring and scaling y and u (TWOSTEP-style, Alonso &
// Shuster 2002: the intercept bᵀMb is eliminated by centring the equations, which is what keeps
// the normal matrix well conditioned). The products bᵀMb, SᵀMb, SᵀMS are treated as free unknowns
// and discarded; then b = M⁻¹(Mb), S = M⁻¹(MS), and A is the lower-triangular factor with
// M = AᵀA ("reverse" Cholesky: Cholesky of the row- and column-reversed M, reversed back).
//
// Lower model levels use the same equation with fewer unknowns: kBias fixes M = I (TWOSTEP's
// centred bias solution), kBiasScale a diagonal M, kConstant drops the S terms.
//
// Unknown constant R (ground data): the overall scale is not observable. The linear system is
// solved with R = 1, and the convention is then fixed by the x-axis scale factor a = 1 (x is the
// reference axis; PX4's and Magneto's "sphere radius" is our `reference_nT`). The estimated R is
// then the field magnitude in units of the raw x axis. kBias with unknown R keeps T = I and
// estimates R directly.

#include <Eigen/Core>
#include <string>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {

/// Deterministic subsample of the closed-form start: every ⌈N / n⌉-th sample is used, with
/// n = max(max_samples, kClosedFormSamplesPerUnknown × the number of linear unknowns). The start
/// only has to land in the basin of the refinement, which uses every sample.
constexpr Eigen::Index kClosedFormMaxSamples = 5000;
constexpr Eigen::Index kClosedFormSamplesPerUnknown = 40;
/// Above this many channels the exact linear start (whose nuisance products SᵀMS add K(K+1)/2
/// unknowns: 2080 at K = 64, an O(K⁶) solve) is replaced by two stages: the constant-level
/// closed form for the shape and bias, then Gauss–Newton on the bias and S with the shape held
/// (3 + 3K unknowns, linear but for the unit vector); the refinement then fits everything.
constexpr int kClosedFormMaxQuadraticChannels = 16;

struct ClosedFormResult {
  bool ok = false;          ///< false: the linear system was singular or the solution unusable
  std::string message;      ///< why not ok, or notes (e.g. M was not positive definite)
  SensorModel model;        ///< K channels; parameters the level does not estimate are nominal
  double reference_nT = 0;  ///< estimated |B| (kUnknownConstant), else 0
  /// M came out positive definite; if not, its eigenvalues were clamped to 1e-3·λ_max and the
  /// start is only a rough guess (the data probably do not cover enough directions).
  bool positive_definite = true;
  Eigen::Index samples_used = 0;
};

/// Computes the start for `level` from `data` (which must have ref_nT when `reference` is
/// kGiven). Uses at most `max_samples` samples (a deterministic stride). Never throws for
/// numerical trouble (see `ok`).
ClosedFormResult ClosedFormStart(const DatasetView& data, ModelLevel level, ReferenceMode reference,
                                 Eigen::Index max_samples = kClosedFormMaxSamples);

/// M = AᵀA -> A lower-triangular with positive diagonal. Returns false if M is not positive
/// definite.
bool ReverseCholesky(const Eigen::Matrix3d& m, Eigen::Matrix3d* a_lower);

}  // namespace magcal
