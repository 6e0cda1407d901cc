// Levenberg–Marquardt on the binned problem: every step by block elimination (block_normal.h).
#include <algorithm>
#include <cmath>

#include "binned_problem.h"
#include "magcal/core/angles.h"

namespace magcal::estimation_detail {
namespace {

bool Admissible(const BinnedProblem& pb, const BinnedState& st) {
  for (int j = 0; j < pb.num_bins(); ++j) {
    const Eigen::VectorXd ext = st.BinExt(pb, j);
    if (!ext.allFinite()) return false;
    const SensorModel m = SensorModel::Unpack(ext.head(pb.np));
    // a, b, c > 0: a reflected solution fits the magnitudes and gets every vector wrong.
    if (!(m.a > 0 && m.b > 0 && m.c > 0)) return false;
    if (!(std::abs(m.rho) < kHalfPi && std::abs(m.phi) < kHalfPi && std::abs(m.lambda) < kHalfPi))
      return false;
    if (pb.unknown_reference && !(ext[pb.np] > 0)) return false;
  }
  return true;
}

/// g·δ and δᵀHδ of a block step.
void StepProducts(const BlockNormal& ne, const Eigen::VectorXd& ds,
                  const std::vector<Eigen::VectorXd>& dl, double* g_dot, double* quad) {
  *g_dot = ne.gs.dot(ds);
  *quad = ds.dot(ne.hss * ds);
  for (int j = 0; j < ne.num_bins(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    *g_dot += ne.gl[jj].dot(dl[jj]);
    *quad += dl[jj].dot(ne.hll[jj] * dl[jj]) + 2.0 * dl[jj].dot(ne.hls[jj] * ds);
  }
}

BinnedState Apply(const BinnedProblem& pb, const BinnedState& st, const Eigen::VectorXd& ds,
                  const std::vector<Eigen::VectorXd>& dl, double* step_norm2, double* x_norm2) {
  BinnedState out = st;
  *step_norm2 = ds.squaredNorm();
  *x_norm2 = 0.0;
  for (std::size_t c = 0; c < pb.shared.size(); ++c) {
    const int index = pb.free[static_cast<std::size_t>(pb.shared[c])];
    *x_norm2 += st.shared_ext[index] * st.shared_ext[index];
    out.shared_ext[index] += ds[static_cast<Eigen::Index>(c)];
  }
  for (std::size_t j = 0; j < out.local.size(); ++j) {
    *x_norm2 += st.local[j].squaredNorm();
    *step_norm2 += dl[j].squaredNorm();
    out.local[j] += dl[j];
  }
  return out;
}

}  // namespace

BinnedLmOutcome RefineBinned(const BinnedProblem& pb, const BinnedState& start,
                             const FitOptions& opt) {
  BinnedLmOutcome out;
  out.state = start;
  out.ne = AccumulateBinned(pb, out.state, true);
  out.summary.initial_cost = out.ne.cost;
  if (!out.ne.finite || !std::isfinite(out.ne.cost)) {
    out.summary.status = FitStatus::kFailed;
    out.summary.message = "the cost at the start is not finite";
    out.summary.final_cost = out.ne.cost;
    return out;
  }
  double mu = 1e-4, nu = 2.0;
  out.summary.status = FitStatus::kMaxIterations;
  out.summary.message = "stopped at the iteration limit";
  auto reject = [&](double limit, FitStatus status, const char* message) {
    mu *= nu;
    nu *= 2;
    if (mu <= limit) return false;
    out.summary.status = status;
    out.summary.message = message;
    return true;
  };
  for (int iter = 1; iter <= opt.max_iterations; ++iter) {
    out.summary.iterations = iter;
    Eigen::VectorXd ds;
    std::vector<Eigen::VectorXd> dl;
    if (!SolveBlockNormal(out.ne, mu, &ds, &dl)) {
      if (reject(1e30, FitStatus::kFailed, "the normal matrix is singular")) break;
      continue;
    }
    double g_dot = 0.0, quad = 0.0;
    StepProducts(out.ne, ds, dl, &g_dot, &quad);
    const double predicted = -(g_dot + 0.5 * quad);
    if (!(predicted > opt.function_tolerance * out.ne.cost)) {
      out.summary.status = FitStatus::kConverged;
      out.summary.message = "the predicted decrease of the cost is below function_tolerance";
      break;
    }
    double step2 = 0.0, x2 = 0.0;
    BinnedState trial = Apply(pb, out.state, ds, dl, &step2, &x2);
    if (!Admissible(pb, trial)) {
      ++out.reflected_steps;
      mu *= nu;
      nu *= 2;
      continue;
    }
    BlockNormal ne_trial = AccumulateBinned(pb, trial, true);
    const double actual = out.ne.cost - ne_trial.cost;
    if (!(ne_trial.finite && std::isfinite(ne_trial.cost) && actual > 0)) {
      if (reject(1e20, FitStatus::kConverged, "no step decreases the cost any further")) break;
      continue;
    }
    const double ratio = actual / predicted;
    mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
    nu = 2.0;
    const double old_cost = out.ne.cost;
    out.state = std::move(trial);
    out.ne = std::move(ne_trial);
    if (actual <= opt.function_tolerance * old_cost) {
      out.summary.status = FitStatus::kConverged;
      out.summary.message = "the relative decrease of the cost is below function_tolerance";
      break;
    }
    if (std::sqrt(step2) <= opt.parameter_tolerance * (std::sqrt(x2) + opt.parameter_tolerance)) {
      out.summary.status = FitStatus::kConverged;
      out.summary.message = "the relative step is below parameter_tolerance";
      break;
    }
  }
  out.summary.final_cost = out.ne.cost;
  return out;
}

}  // namespace magcal::estimation_detail
