// Levenberg–Marquardt (levenberg_marquardt.h) on the binned problem: every step by block
// elimination (block_normal.h).
#include <algorithm>
#include <cmath>

#include "binned_problem.h"
#include "levenberg_marquardt.h"

namespace magcal::estimation_detail {
namespace {

/// The binned problem for the driver: block-eliminated steps over the shared and per-bin values.
struct BlockLmProblem {
  using State = BinnedState;
  using Normal = BlockNormal;
  struct Step {
    Eigen::VectorXd shared;              ///< δ of the shared parameters
    std::vector<Eigen::VectorXd> local;  ///< δ of each bin's own parameters
  };
  const BinnedProblem& pb;

  Normal Evaluate(const State& st) const { return AccumulateBinned(pb, st, true); }
  bool Solve(const Normal& ne, double mu, Step* step) const {
    return SolveBlockNormal(ne, mu, &step->shared, &step->local);
  }
  /// −(g·δ + ½δᵀHδ) of a block step.
  double PredictedDecrease(const Normal& ne, const Step& step) const {
    const Eigen::VectorXd& ds = step.shared;
    double g_dot = ne.gs.dot(ds);
    double quad = ds.dot(ne.hss * ds);
    for (int j = 0; j < ne.num_bins(); ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const Eigen::VectorXd& dl = step.local[jj];
      g_dot += ne.gl[jj].dot(dl);
      quad += dl.dot(ne.hll[jj] * dl) + 2.0 * dl.dot(ne.hls[jj] * ds);
    }
    return -(g_dot + 0.5 * quad);
  }
  State Apply(const State& st, const Step& step, double* step_norm, double* x_norm) const {
    State out = st;
    double step2 = step.shared.squaredNorm();
    double x2 = 0.0;
    for (std::size_t c = 0; c < pb.shared.size(); ++c) {
      const int index = pb.free[static_cast<std::size_t>(pb.shared[c])];
      x2 += st.shared_ext[index] * st.shared_ext[index];
      out.shared_ext[index] += step.shared[static_cast<Eigen::Index>(c)];
    }
    for (std::size_t j = 0; j < out.local.size(); ++j) {
      x2 += st.local[j].squaredNorm();
      step2 += step.local[j].squaredNorm();
      out.local[j] += step.local[j];
    }
    *step_norm = std::sqrt(step2);
    *x_norm = std::sqrt(x2);
    return out;
  }
  bool Admissible(const State& st) const {
    for (int j = 0; j < pb.num_bins(); ++j) {
      const Eigen::VectorXd ext = st.BinExt(pb, j);
      if (!ext.allFinite() || !ModelAdmissible(ext, pb.k, pb.unknown_reference)) return false;
    }
    return true;
  }
};

}  // namespace

BinnedLmOutcome RefineBinned(const BinnedProblem& pb, const BinnedState& start,
                             const FitOptions& opt) {
  return MinimizeLm(BlockLmProblem{pb}, start, LmOptions::Of(opt));
}

}  // namespace magcal::estimation_detail
