#include "refine.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <vector>

#include "magcal/core/statistics.h"
#include "magcal/estimation/magnitude_residual.h"

namespace magcal::estimation_detail {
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
  return magcal::RobustSigma(std::move(r));
}

LmOutcome Refine(const Problem& problem, const Eigen::VectorXd& ext0, const FitOptions& opt) {
  const int k = problem.data->num_channels();
  const ExtLayout layout{NumParameters(k)};
  DenseLmProblem<NormalEquations> lm;
  lm.free = problem.free;
  lm.num_channels = k;
  lm.unknown_reference = problem.unknown_reference;
  lm.evaluate = [&](const Eigen::VectorXd& ext) {
    return Accumulate(problem, SensorModel::Unpack(ext.head(layout.np)), ext[layout.np], true,
                      TermValues::FromExt(ext, layout));
  };
  lm.extra_admissible = [&](const Eigen::VectorXd& ext) {
    const TermSetup& ts = problem.terms;
    if (ts.time_shift() && !(std::abs(ext[layout.Tau()]) <= ts.time_shift_max_s)) return false;
    // A scale factor that would change by half or more over the data.
    return !ts.temperature() ||
           ext.segment<3>(layout.K(0)).cwiseAbs().maxCoeff() * ts.temperature_max_abs_delta_degC <
               0.5;
  };
  return MinimizeLm(lm, ext0, LmOptions::Of(opt));
}

}  // namespace magcal::estimation_detail
