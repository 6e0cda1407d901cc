#pragma once
// The binned fit's problem: the data of each bin, which level parameters are shared and which
// are the bins' own, the state (shared vector + per-bin values), the block-sparse normal
// equations at a state, the closed-form start per bin and the Levenberg–Marquardt refinement.
// Internal to magcal_estimation.

#include <Eigen/Core>
#include <vector>

#include "block_normal.h"
#include "levenberg_marquardt.h"
#include "magcal/core/dataset.h"
#include "magcal/estimation/binned_fit.h"

namespace magcal::estimation_detail {

struct BinnedProblem {
  std::vector<Dataset> bin_data;  ///< the samples of each bin (copies, in data order)
  std::vector<std::vector<Eigen::Index>> index;  ///< per bin, the samples' indices in the data
  int k = 0;                      ///< channels
  int np = 9;                     ///< 9 + 3K
  bool unknown_reference = false;
  std::vector<int> free;          ///< the level's free indices into [packed model, R], ascending
  std::vector<int> shared;        ///< positions in `free` of the shared parameters
  std::vector<int> local;         ///< positions in `free` of the per-bin parameters
  LossFunction loss = LossFunction::kSquared;
  double loss_scale_nT = 1.0;
  int num_threads = 1;
  int num_bins() const { return static_cast<int>(bin_data.size()); }
};

/// Values of every parameter: the shared extended vector [packed model, R] (its per-bin entries
/// unused) and each bin's own values (in the order of BinnedProblem::local).
struct BinnedState {
  Eigen::VectorXd shared_ext;
  std::vector<Eigen::VectorXd> local;
  /// Bin j's extended vector [packed model, R].
  Eigen::VectorXd BinExt(const BinnedProblem& pb, int j) const;
};

/// The problem for `options` on `data` binned by `bins` (throws InputError for bins that do not
/// match the data).
BinnedProblem MakeBinnedProblem(const Dataset& data, const BinAssignment& bins,
                                const BinnedFitOptions& options);

/// The block normal equations at `state` (with_jacobian false: the cost only).
BlockNormal AccumulateBinned(const BinnedProblem& pb, const BinnedState& state,
                             bool with_jacobian);

/// The closed-form start per bin, the shared parameters averaged over the bins (weighted by the
/// samples); a bin whose start fails takes the average. `notes` receives what went wrong.
BinnedState BinnedStart(const BinnedProblem& pb, const FitOptions& options,
                        std::vector<std::string>* notes);

/// The refinement's result: x = the state at the solution, its block normal equations, ...
using BinnedLmOutcome = LmRun<BinnedState, BlockNormal>;

/// Levenberg–Marquardt (levenberg_marquardt.h) with block-eliminated steps.
BinnedLmOutcome RefineBinned(const BinnedProblem& pb, const BinnedState& start,
                             const FitOptions& options);

}  // namespace magcal::estimation_detail
