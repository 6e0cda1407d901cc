#pragma once
// Gauss–Newton normal equations of the magnitude residual, accumulated over chunks of samples
// (never an N×p Jacobian), optionally on several threads. Internal to magcal_estimation.

#include <Eigen/Core>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/estimation/calibrate.h"
#include "terms.h"

namespace magcal::estimation_detail {

/// Which samples take part in a fit: all of them, or alternating blocks (for hold-out RMSE).
struct SampleSelection {
  Eigen::Index block_length = 0;  ///< 0: every sample; else blocks of this many samples
  int parity = 0;                 ///< with blocks: use the samples of blocks i with i % 2 == parity
  Eigen::Index offset = 0;        ///< global index of local sample 0 (a chunk of a larger set)
  bool Uses(Eigen::Index i) const {
    return block_length == 0 || static_cast<int>(((i + offset) / block_length) % 2) == parity;
  }
  /// Selected samples among the global indices [0, i).
  Eigen::Index SelectedBefore(Eigen::Index i) const {
    if (block_length == 0) return i;
    const Eigen::Index full = i / block_length;
    Eigen::Index n = (parity == 0 ? (full + 1) / 2 : full / 2) * block_length;
    if (full % 2 == parity) n += i - full * block_length;
    return n;
  }
};

/// Which code accumulates the normal equations (normal_equations.cpp).
enum class KernelChoice {
  kAuto,      ///< the AVX2 + FMA kernel when the CPU has it, the problem has no model terms and
              ///< the environment variable MAGCAL_DISABLE_AVX2 is unset (or "0"); else portable
  kPortable,  ///< the portable (Eigen, baseline instruction set) kernel
  kAvx2,      ///< the AVX2 + FMA kernel; std::logic_error if unavailable or with model terms
};

/// True when KernelChoice::kAuto selects the AVX2 kernel for problems without model terms.
bool Avx2KernelSelected();

/// The problem the normal equations are accumulated for.
struct Problem {
  const DatasetView* data = nullptr;
  /// Free parameters as indices into the extended vector (terms.h: [packed model (9 + 3K), R, τ,
  /// k_x, k_y, k_z]); index 9 + 3K is the unknown constant reference magnitude
  /// (kUnknownConstant only), τ and k only with their term on.
  std::vector<int> free;
  bool unknown_reference = false;
  LossFunction loss = LossFunction::kSquared;
  double loss_scale_nT = 1.0;  ///< s of the robust loss (unused for kSquared)
  SampleSelection selection;
  int num_threads = 1;
  TermSetup terms;                            ///< the model terms switched on (none by default)
  KernelChoice kernel = KernelChoice::kAuto;  ///< for tests comparing the two kernels
};

/// ½Σρ(r²), JᵀWJ and JᵀWr over the selected samples, W = ρ'(r²) (IRLS weights).
struct NormalEquations {
  Eigen::MatrixXd jtj;           ///< p×p, both triangles filled
  Eigen::VectorXd jtr;           ///< p
  double cost = 0.0;             ///< ½Σρ(r_i²) (nT²)
  double sum_weight = 0.0;       ///< Σρ'
  double sum_weighted_r2 = 0.0;  ///< Σρ'·r² (nT²)
  Eigen::Index count = 0;        ///< samples used
  bool finite = true;            ///< false if any residual was not finite
};

/// The covariance σ²·(JᵀWJ)⁻¹ of the p free parameters from normal equations `jtj` (p×p),
/// with σ² = Σρ'r² / (Σρ' − p) the residual variance: the pseudo-inverse of JᵀWJ scaled to unit
/// diagonal (eigenvalues ≤ 0 dropped, so an unobservable direction gets zero variance rather
/// than a division by zero). `condition` (if non-null) receives the scaled matrix's condition
/// number (∞ when singular). p >= 1.
Eigen::MatrixXd FreeCovariance(const Eigen::MatrixXd& jtj, double sum_weight,
                               double sum_weighted_r2, double* condition);

/// Robust loss ρ(s) of s = r² and its derivative ρ'(s) (Ceres convention: cost ½ρ(r²)).
void EvaluateLoss(LossFunction loss, double scale_nT, double r2, double* rho, double* drho);

/// Accumulates the normal equations at `model` (and reference magnitude `reference_nT` when
/// the problem has an unknown reference) and the term values `terms` (used only for the terms
/// the problem switches on). With `with_jacobian` false only the cost is computed.
NormalEquations Accumulate(const Problem& problem, const SensorModel& model, double reference_nT,
                           bool with_jacobian, const TermValues& terms = {});

}  // namespace magcal::estimation_detail
