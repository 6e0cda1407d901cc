#include "normal_equations.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <thread>

#include "magcal/estimation/magnitude_residual.h"

namespace magcal::estimation_detail {

void EvaluateLoss(LossFunction loss, double scale_nT, double r2, double* rho, double* drho) {
  switch (loss) {
    case LossFunction::kSquared:
      *rho = r2;
      *drho = 1.0;
      return;
    case LossFunction::kHuber: {
      const double k2 = scale_nT * scale_nT;
      if (r2 <= k2) {
        *rho = r2;
        *drho = 1.0;
      } else {
        const double r = std::sqrt(r2);
        *rho = 2.0 * scale_nT * r - k2;
        *drho = scale_nT / r;
      }
      return;
    }
    case LossFunction::kCauchy: {
      const double k2 = scale_nT * scale_nT;
      *rho = k2 * std::log1p(r2 / k2);
      *drho = 1.0 / (1.0 + r2 / k2);
      return;
    }
  }
}

namespace {

// Rows per blocked rank update: the block (p × kBlock) stays in L1/L2 cache.
constexpr int kBlock = 256;

void AccumulateRange(const Problem& pb, const MagnitudeResidual& residual, double reference_nT,
                     bool with_jacobian, Eigen::Index begin, Eigen::Index end,
                     NormalEquations* out) {
  const Dataset& d = *pb.data;
  const int k = d.num_channels();
  const int p_ext = NumParameters(k) + 1;
  const int p = static_cast<int>(pb.free.size());
  const bool has_ref = d.has_reference() && !pb.unknown_reference;
  const double* raw = d.raw_nT.data();
  const double* aux = k > 0 ? d.aux.data() : nullptr;
  const double* ref = has_ref ? d.ref_nT.data() : nullptr;

  NormalEquations& ne = *out;
  ne.jtj.setZero(p, p);
  ne.jtr.setZero(p);
  Eigen::MatrixXd block(p, kBlock);  // one column per sample: contiguous writes
  Eigen::VectorXd wr(kBlock);
  std::vector<double> jac(static_cast<std::size_t>(p_ext), 0.0);
  jac[static_cast<std::size_t>(p_ext - 1)] = -1.0;  // ∂r/∂R
  int fill = 0;
  auto flush = [&]() {
    if (fill == 0) return;
    auto b = block.leftCols(fill);
    ne.jtj.selfadjointView<Eigen::Lower>().rankUpdate(b);
    ne.jtr.noalias() += b * wr.head(fill);
    fill = 0;
  };
  for (Eigen::Index i = begin; i < end; ++i) {
    if (!pb.selection.Uses(i)) continue;
    const double r_i = has_ref ? ref[i] : reference_nT;
    const double* u = aux ? aux + static_cast<std::ptrdiff_t>(k) * i : nullptr;
    const double r = residual.Evaluate(raw + 3 * i, u, r_i, with_jacobian ? jac.data() : nullptr);
    if (!std::isfinite(r)) {
      ne.finite = false;
      continue;
    }
    double rho, drho;
    EvaluateLoss(pb.loss, pb.loss_scale_nT, r * r, &rho, &drho);
    ne.cost += 0.5 * rho;
    ne.sum_weight += drho;
    ne.sum_weighted_r2 += drho * r * r;
    ++ne.count;
    if (!with_jacobian) continue;
    const double sw = std::sqrt(drho);
    double* col = block.col(fill).data();
    for (int j = 0; j < p; ++j) col[j] = sw * jac[static_cast<std::size_t>(pb.free[j])];
    wr[fill] = sw * r;
    if (++fill == kBlock) flush();
  }
  flush();
}

}  // namespace

NormalEquations Accumulate(const Problem& problem, const SensorModel& model, double reference_nT,
                           bool with_jacobian) {
  const MagnitudeResidual residual(model);
  const Eigen::Index n = problem.data->size();
  const int threads = static_cast<int>(
      std::max<Eigen::Index>(1, std::min<Eigen::Index>(problem.num_threads, n / 4096 + 1)));
  std::vector<NormalEquations> parts(static_cast<std::size_t>(threads));
  if (threads == 1) {
    AccumulateRange(problem, residual, reference_nT, with_jacobian, 0, n, &parts[0]);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) {
      const Eigen::Index begin = n * t / threads;
      const Eigen::Index end = n * (t + 1) / threads;
      pool.emplace_back(AccumulateRange, std::cref(problem), std::cref(residual), reference_nT,
                        with_jacobian, begin, end, &parts[static_cast<std::size_t>(t)]);
    }
    for (auto& th : pool) th.join();
  }
  NormalEquations total = std::move(parts[0]);
  for (std::size_t t = 1; t < parts.size(); ++t) {
    total.jtj += parts[t].jtj;
    total.jtr += parts[t].jtr;
    total.cost += parts[t].cost;
    total.sum_weight += parts[t].sum_weight;
    total.sum_weighted_r2 += parts[t].sum_weighted_r2;
    total.count += parts[t].count;
    total.finite = total.finite && parts[t].finite;
  }
  total.jtj = total.jtj.selfadjointView<Eigen::Lower>();
  return total;
}

}  // namespace magcal::estimation_detail
