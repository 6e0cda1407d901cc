#pragma once
// The one Levenberg–Marquardt driver of the fits: Marquardt's diagonal damping (Marquardt 1963,
// "An algorithm for least-squares estimation of nonlinear parameters") with Nielsen's damping
// update (Nielsen 1999, "Damping parameter in Marquardt's method", IMM-REP-1999-05; Madsen,
// Nielsen & Tingleff 2004, "Methods for non-linear least squares problems", §3.2).
//
// The driver owns the iteration: damping, trial steps, acceptance, the stopping rules and the
// summary. A problem supplies what differs between the fits:
//   using State, Normal, Step;
//   Normal Evaluate(const State&) const;     normal equations at a state; Normal has the members
//                                            `double cost` (½Σρ(r²), nT²) and `bool finite`
//   bool Solve(const Normal&, double mu, Step*) const;
//                                            the step of (H + μ·diag H)δ = −g; false if singular
//   double PredictedDecrease(const Normal&, const Step&) const;   −(gᵀδ + ½δᵀHδ)
//   State Apply(const State&, const Step&, double* step_norm, double* x_norm) const;
//                                            x + δ, with |δ| and |x| over the free parameters
//   bool Admissible(const State&) const;     false for a reflected axis, an angle at 90°, ...
// DenseLmProblem is the problem of a dense normal matrix over the free entries of an extended
// vector (the partial-sum fit, the extended in-memory fit, the vector fit); the binned fit's
// block-eliminated steps are another (binned_refine.cpp). Internal to magcal_estimation.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "magcal/core/sensor_model.h"
#include "magcal/estimation/calibrate.h"

namespace magcal::estimation_detail {

/// Options of the driver. Plain struct with documented defaults (those of FitOptions).
struct LmOptions {
  /// Trial steps at the most (accepted or not). Default 50.
  int max_iterations = 50;
  /// Converged when the predicted or the actual decrease of the cost is at most this fraction of
  /// the cost. Default 1e-12.
  double function_tolerance = 1e-12;
  /// Converged when |δ| <= tol·(|x| + tol) over the free parameters. Default 1e-10.
  double parameter_tolerance = 1e-10;
  /// μ at the start, relative to the diagonal of JᵀWJ. Default 1e-4.
  double initial_damping = 1e-4;
  /// μ beyond which a damped matrix that does not factor is called singular (status kFailed).
  /// Default 1e30.
  double singular_damping = 1e30;
  /// μ beyond which no step that decreases the cost is looked for (status kConverged at the
  /// current point). Default 1e20.
  double stall_damping = 1e20;
  /// Called at the start (done 0), after each trial step but the last, and once at the end
  /// (`finished`), with `phase` as the phase (see FitOptions::progress). Empty: none.
  ProgressCallback progress;
  std::string phase = "fitting";

  /// The driver's options of a fit (its iteration limit and tolerances).
  static LmOptions Of(const FitOptions& fit);
  /// True if usable; otherwise `why` (if non-null) receives the reason.
  bool IsValid(std::string* why = nullptr) const;
};

/// The driver's result: the state and normal equations at the solution, the summary (status,
/// iterations, initial and final cost) and the trial steps rejected as inadmissible.
template <class State, class Normal>
struct LmRun {
  State x;
  Normal normal;
  FitSummary summary;
  int reflected_steps = 0;
};

/// Minimises the problem's cost from `start` (see the file comment for what `problem` supplies).
/// Never throws for numerical trouble: the summary says why it stopped. Invalid `options` are a
/// bug of the caller (the fits validate theirs first): std::logic_error.
template <class Problem>
LmRun<typename Problem::State, typename Problem::Normal> MinimizeLm(const Problem& problem,
                                                                    typename Problem::State start,
                                                                    const LmOptions& options) {
  if (std::string why; !options.IsValid(&why)) {
    throw std::logic_error("Levenberg-Marquardt options: " + why);
  }
  Progress report;  // done = 0 at the start, the trial steps so far after each
  report.phase = options.phase;
  report.unit = "iterations";
  if (options.progress) options.progress(report);
  LmRun<typename Problem::State, typename Problem::Normal> out;
  FitSummary& sum = out.summary;
  out.x = std::move(start);
  out.normal = problem.Evaluate(out.x);
  sum.initial_cost = out.normal.cost;
  if (!out.normal.finite || !std::isfinite(out.normal.cost)) {
    sum.status = FitStatus::kFailed;
    sum.message = "the cost at the start is not finite";
    sum.final_cost = out.normal.cost;
    return out;
  }
  double mu = options.initial_damping;
  double nu = 2.0;
  sum.status = FitStatus::kMaxIterations;
  sum.message = "stopped at the iteration limit";
  // A rejected step: more damping; true (stop with `status`) once μ passes `limit`.
  auto damp_more = [&](double limit, FitStatus status, const char* message) {
    mu *= nu;
    nu *= 2;
    if (mu <= limit) return false;
    sum.status = status;
    sum.message = message;
    return true;
  };
  for (int iter = 1; iter <= options.max_iterations; ++iter) {
    sum.iterations = iter;
    if (options.progress && iter > 1) {
      report.done = static_cast<std::size_t>(iter - 1);
      options.progress(report);
    }
    typename Problem::Step step;
    if (!problem.Solve(out.normal, mu, &step)) {
      if (damp_more(options.singular_damping, FitStatus::kFailed, "the normal matrix is singular"))
        break;
      continue;
    }
    const double predicted = problem.PredictedDecrease(out.normal, step);
    if (!(predicted > options.function_tolerance * out.normal.cost)) {
      sum.status = FitStatus::kConverged;
      sum.message = "the predicted decrease of the cost is below function_tolerance";
      break;
    }
    double step_norm = 0.0, x_norm = 0.0;
    typename Problem::State trial = problem.Apply(out.x, step, &step_norm, &x_norm);
    if (!problem.Admissible(trial)) {
      ++out.reflected_steps;
      mu *= nu;
      nu *= 2;
      continue;
    }
    typename Problem::Normal normal_trial = problem.Evaluate(trial);
    const double actual = out.normal.cost - normal_trial.cost;
    if (!(normal_trial.finite && std::isfinite(normal_trial.cost) && actual > 0)) {
      if (damp_more(options.stall_damping, FitStatus::kConverged,
                    "no step decreases the cost any further"))
        break;
      continue;
    }
    const double ratio = actual / predicted;
    mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
    nu = 2.0;
    const double old_cost = out.normal.cost;
    out.x = std::move(trial);
    out.normal = std::move(normal_trial);
    if (actual <= options.function_tolerance * old_cost) {
      sum.status = FitStatus::kConverged;
      sum.message = "the relative decrease of the cost is below function_tolerance";
      break;
    }
    if (step_norm <= options.parameter_tolerance * (x_norm + options.parameter_tolerance)) {
      sum.status = FitStatus::kConverged;
      sum.message = "the relative step is below parameter_tolerance";
      break;
    }
  }
  sum.final_cost = out.normal.cost;
  if (options.progress) {
    report.done = static_cast<std::size_t>(sum.iterations);
    report.finished = true;
    options.progress(report);
  }
  return out;
}

/// True if the sensor model in the first 9 + 3K entries of `ext` is admissible: a, b, c > 0 (a
/// reflected solution fits the magnitudes and gets every vector wrong), |ρ|, |φ|, |λ| < 90°, and,
/// with an unknown reference, R = ext[9 + 3K] > 0.
bool ModelAdmissible(const Eigen::VectorXd& ext, int num_channels, bool unknown_reference);

/// The problem of a dense normal matrix over the free entries `free` of an extended vector
/// [SensorModel::Pack() (9 + 3K), R (nT), further entries]: `evaluate(x)` returns the normal
/// equations (members jtj (p×p), jtr (p), cost, finite) over the free entries at x.
/// `extra_admissible` (optional) adds bounds on the entries after the model (model terms).
template <class NormalT>
struct DenseLmProblem {
  using State = Eigen::VectorXd;
  using Normal = NormalT;
  using Step = Eigen::VectorXd;

  std::function<Normal(const Eigen::VectorXd&)> evaluate;
  std::vector<int> free;
  int num_channels = 0;
  bool unknown_reference = false;
  std::function<bool(const Eigen::VectorXd&)> extra_admissible;

  Normal Evaluate(const State& x) const { return evaluate(x); }
  bool Solve(const Normal& ne, double mu, Step* delta) const {
    Eigen::MatrixXd damped = ne.jtj;
    damped.diagonal() += mu * ne.jtj.diagonal().cwiseMax(1e-300);
    Eigen::LLT<Eigen::MatrixXd> llt(damped);
    if (llt.info() != Eigen::Success) return false;
    *delta = -llt.solve(ne.jtr);
    return delta->size() == static_cast<Eigen::Index>(free.size()) && delta->allFinite();
  }
  double PredictedDecrease(const Normal& ne, const Step& delta) const {
    return -(ne.jtr.dot(delta) + 0.5 * delta.dot(ne.jtj * delta));
  }
  State Apply(const State& x, const Step& delta, double* step_norm, double* x_norm) const {
    State trial = x;
    double x2 = 0.0;
    for (std::size_t j = 0; j < free.size(); ++j) {
      x2 += x[free[j]] * x[free[j]];
      trial[free[j]] += delta[static_cast<Eigen::Index>(j)];
    }
    *step_norm = delta.norm();
    *x_norm = std::sqrt(x2);
    return trial;
  }
  bool Admissible(const State& x) const {
    if (!ModelAdmissible(x, num_channels, unknown_reference)) return false;
    if (extra_admissible && !extra_admissible(x)) return false;
    return x.allFinite();
  }
};

/// The refinement with the robust loss scale chosen when automatic (options.loss_scale_nT == 0
/// with a robust loss): 2.5 × the robust σ of the residuals at the start, then, if the refined
/// residuals give a scale below 0.8 × that (the start's residuals overstate σ when the start is
/// biased, e.g. by outliers), once more from the solution with the new scale. `robust_sigma(x)`
/// is the robust σ (nT) at x, `set_scale` sets the scale the next `refine(x)` uses. The summary's
/// iterations count both runs and its initial cost is the first run's (in the first scale).
template <class Run>
Run RefineWithLossScale(const FitOptions& options, const Eigen::VectorXd& start,
                        const std::function<double(const Eigen::VectorXd&)>& robust_sigma,
                        const std::function<void(double)>& set_scale,
                        const std::function<Run(const Eigen::VectorXd&)>& refine) {
  const bool automatic = options.loss != LossFunction::kSquared && options.loss_scale_nT == 0.0;
  double scale = options.loss_scale_nT;
  if (automatic) scale = 2.5 * std::max(robust_sigma(start), 1e-9);
  set_scale(scale);
  Run run = refine(start);
  if (!automatic || !run.summary.IsUsable()) return run;
  const double refined = 2.5 * std::max(robust_sigma(run.x), 1e-9);
  if (!(refined < 0.8 * scale)) return run;
  set_scale(refined);
  const double first_initial = run.summary.initial_cost;
  const int first_iterations = run.summary.iterations;
  run = refine(run.x);
  run.summary.iterations += first_iterations;
  run.summary.initial_cost = first_initial;
  return run;
}

}  // namespace magcal::estimation_detail
