#include "refine.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <vector>

#include "magcal/estimation/magnitude_residual.h"

namespace magcal::estimation_detail {
namespace {
constexpr double kHalfPi = 1.5707963267948966;
}  // namespace

double RobustSigma(const SensorModel& model, double reference_nT, const DatasetView& data,
                   const SampleSelection& sel, bool unknown_reference, const TermSetup& terms,
                   const TermValues& values) {
  const TermResidual res(model, terms, values, data);
  const Eigen::Index n = data.size();
  const Eigen::Index stride = std::max<Eigen::Index>(1, n / kRobustSigmaSamples);
  std::vector<double> r;
  r.reserve(static_cast<std::size_t>(n / stride + 1));
  for (Eigen::Index i = 0; i < n; i += stride) {
    if (!sel.Uses(i)) continue;
    const double ref = unknown_reference ? reference_nT : data.ref_nT[i];
    const double v = res.Evaluate(i, ref);
    if (std::isfinite(v)) r.push_back(v);
  }
  if (r.empty()) return 0.0;
  auto mid = r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2);
  std::nth_element(r.begin(), mid, r.end());
  const double med = *mid;
  for (double& v : r) v = std::abs(v - med);
  std::nth_element(r.begin(), mid, r.end());
  return 1.4826 * *mid;
}

LmOutcome Refine(const Problem& problem, const Eigen::VectorXd& ext0, const FitOptions& opt) {
  const int k = problem.data->num_channels();
  const int np = NumParameters(k);
  const ExtLayout layout{np};
  const int p = static_cast<int>(problem.free.size());
  LmOutcome out;
  out.ext = ext0;
  auto terms_of = [&](const Eigen::VectorXd& ext) { return TermValues::FromExt(ext, layout); };
  auto model_of = [&](const Eigen::VectorXd& ext) { return SensorModel::Unpack(ext.head(np)); };
  auto admissible = [&](const Eigen::VectorXd& ext) {
    const SensorModel m = model_of(ext);
    // a, b, c > 0: a reflected solution fits the magnitudes and gets every vector wrong.
    if (!(m.a > 0 && m.b > 0 && m.c > 0)) return false;
    if (!(std::abs(m.rho) < kHalfPi && std::abs(m.phi) < kHalfPi && std::abs(m.lambda) < kHalfPi))
      return false;
    if (problem.unknown_reference && !(ext[np] > 0)) return false;
    const TermSetup& ts = problem.terms;
    if (ts.time_shift() && !(std::abs(ext[layout.Tau()]) <= ts.time_shift_max_s)) return false;
    if (ts.temperature() &&
        !(ext.segment<3>(layout.K(0)).cwiseAbs().maxCoeff() * ts.temperature_max_abs_delta_degC <
          0.5)) {
      return false;  // a scale factor would change by half or more over the data
    }
    return ext.allFinite();
  };
  out.ne = Accumulate(problem, model_of(out.ext), out.ext[np], true, terms_of(out.ext));
  out.summary.initial_cost = out.ne.cost;
  if (!out.ne.finite || !std::isfinite(out.ne.cost)) {
    out.summary.status = FitStatus::kFailed;
    out.summary.message = "the cost at the start is not finite";
    out.summary.final_cost = out.ne.cost;
    return out;
  }
  double mu = 1e-4;
  double nu = 2.0;
  out.summary.status = FitStatus::kMaxIterations;
  out.summary.message = "stopped at the iteration limit";
  for (int iter = 1; iter <= opt.max_iterations; ++iter) {
    out.summary.iterations = iter;
    const Eigen::MatrixXd& h = out.ne.jtj;
    const Eigen::VectorXd& g = out.ne.jtr;
    const Eigen::VectorXd diag = h.diagonal().cwiseMax(1e-300);
    Eigen::MatrixXd damped = h;
    damped.diagonal() += mu * diag;
    Eigen::LLT<Eigen::MatrixXd> llt(damped);
    Eigen::VectorXd delta =
        llt.info() == Eigen::Success ? Eigen::VectorXd(-llt.solve(g)) : Eigen::VectorXd();
    if (delta.size() != p || !delta.allFinite()) {
      mu *= nu;
      nu *= 2;
      if (mu > 1e30) {
        out.summary.status = FitStatus::kFailed;
        out.summary.message = "the normal matrix is singular";
        break;
      }
      continue;
    }
    const double predicted = -(g.dot(delta) + 0.5 * delta.dot(h * delta));
    if (!(predicted > opt.function_tolerance * out.ne.cost)) {
      out.summary.status = FitStatus::kConverged;
      out.summary.message = "the predicted decrease of the cost is below function_tolerance";
      break;
    }
    Eigen::VectorXd trial = out.ext;
    for (int j = 0; j < p; ++j) trial[problem.free[static_cast<std::size_t>(j)]] += delta[j];
    if (!admissible(trial)) {
      ++out.reflected_steps;
      mu *= nu;
      nu *= 2;
      continue;
    }
    NormalEquations ne_trial =
        Accumulate(problem, model_of(trial), trial[np], true, terms_of(trial));
    const double actual = out.ne.cost - ne_trial.cost;
    if (ne_trial.finite && std::isfinite(ne_trial.cost) && actual > 0) {
      const double ratio = actual / predicted;
      mu *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
      nu = 2.0;
      const double old_cost = out.ne.cost;
      double x_norm = 0.0;
      for (int j = 0; j < p; ++j) {
        x_norm += out.ext[problem.free[static_cast<std::size_t>(j)]] *
                  out.ext[problem.free[static_cast<std::size_t>(j)]];
      }
      out.ext = trial;
      out.ne = std::move(ne_trial);
      if (actual <= opt.function_tolerance * old_cost) {
        out.summary.status = FitStatus::kConverged;
        out.summary.message = "the relative decrease of the cost is below function_tolerance";
        break;
      }
      if (delta.norm() <= opt.parameter_tolerance * (std::sqrt(x_norm) + opt.parameter_tolerance)) {
        out.summary.status = FitStatus::kConverged;
        out.summary.message = "the relative step is below parameter_tolerance";
        break;
      }
    } else {
      mu *= nu;
      nu *= 2;
      if (mu > 1e20) {
        out.summary.status = FitStatus::kConverged;
        out.summary.message = "no step decreases the cost any further";
        break;
      }
    }
  }
  out.summary.final_cost = out.ne.cost;
  return out;
}

}  // namespace magcal::estimation_detail
