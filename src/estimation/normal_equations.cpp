#include "normal_equations.h"

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <thread>

#include "magcal/estimation/magnitude_residual.h"
#include "normal_equations_avx2.h"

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

// One block of up to kBlock samples at a time, vectorised across samples: the residuals and the
// Jacobian columns are array expressions over the block (structure of arrays), the normal
// equations a blocked rank update JᵀWJ += BᵀB of the kBlock×p block B.
// Longer than the usual limit on purpose: it is the hot kernel of every fit, and its stages
// (corrected field, loss weights, Jacobian columns, rank update) share a dozen block-local arrays
// that stay in cache; split into functions they would be passed around or re-allocated per block.
void AccumulateRange(const Problem& pb, const SensorModel& model, double reference_nT,
                     const TermValues& tv, bool with_jacobian, Eigen::Index begin, Eigen::Index end,
                     NormalEquations* out) {
  using Eigen::ArrayXd;
  const DatasetView& d = *pb.data;
  const int k = d.num_channels();
  const int p = static_cast<int>(pb.free.size());
  const bool has_ref = d.has_reference() && !pb.unknown_reference;
  const Eigen::Matrix3d a_mat = model.Correction();
  const Eigen::Matrix3d a_t = a_mat.transpose();
  const double sr = std::sin(model.rho), cr = std::cos(model.rho);
  const double sp = std::sin(model.phi), cp = std::cos(model.phi);
  const double sl = std::sin(model.lambda), cl = std::cos(model.lambda);
  const Eigen::Matrix3Xd& s_mat = model.s_nT_per_unit;

  NormalEquations& ne = *out;
  ne.jtj.setZero(p, p);
  ne.jtr.setZero(p);
  Eigen::MatrixXd block(kBlock, p);  // one column per parameter: contiguous
  Eigen::MatrixXd zt(kBlock, 3), vt(kBlock, 3), wt(kBlock, 3);
  ArrayXd norm(kBlock), r(kBlock), sw(kBlock), row1(kBlock), row2(kBlock);
  // Model terms (terms.h): shifted channels and their rates, temperature scaling D⁻¹.
  const bool shift = pb.terms.time_shift();
  const bool temp = pb.terms.temperature();
  Eigen::MatrixXd u_sh(shift ? k : 0, shift ? kBlock : 0),
      udot_sh(shift ? k : 0, shift ? kBlock : 0);
  Eigen::MatrixXd dinv_t(temp ? kBlock : 0, 3), wd_t(temp ? kBlock : 0, 3),
      sud_t(shift ? kBlock : 0, 3);
  ArrayXd dtheta(temp ? kBlock : 0);
  for (Eigen::Index b0 = begin; b0 < end; b0 += kBlock) {
    const int cnt = static_cast<int>(std::min<Eigen::Index>(kBlock, end - b0));
    auto z = zt.topRows(cnt);
    auto v = vt.topRows(cnt);
    z = d.raw_nT.middleCols(b0, cnt).transpose();
    z.rowwise() -= model.bias_nT.transpose();
    if (shift) {
      const DatasetView::SeriesMap& ts = d.time_s;
      for (int j = 0; j < cnt; ++j) {
        InterpolateChannels(d, b0 + j, ts[b0 + j] - tv.time_shift_s, u_sh.col(j).data(),
                            udot_sh.col(j).data());
      }
      if (k > 0) z.noalias() -= u_sh.leftCols(cnt).transpose() * s_mat.transpose();
    } else if (k > 0) {
      z.noalias() -= d.aux.middleCols(b0, cnt).transpose() * s_mat.transpose();
    }
    if (temp) {
      const int tc = pb.terms.temperature_channel;
      for (int j = 0; j < cnt; ++j) {
        const double theta = shift ? u_sh(tc, j) : d.aux(tc, b0 + j);
        dtheta[j] = theta - pb.terms.temperature_reference_degC;
        for (int a = 0; a < 3; ++a) {
          dinv_t(j, a) = 1.0 / (1.0 + tv.temperature_scale_per_degC[a] * dtheta[j]);
        }
      }
      z.array() *= dinv_t.topRows(cnt).array();  // z' = D⁻¹z
    }
    v.noalias() = z * a_t;  // rows: (A·z)ᵀ
    norm.head(cnt) = v.rowwise().norm().array();
    if (has_ref) {
      r.head(cnt) = norm.head(cnt) - d.ref_nT.segment(b0, cnt).array();
    } else {
      r.head(cnt) = norm.head(cnt) - reference_nT;
    }
    // Loss, selection and non-finite residuals, per sample.
    for (int j = 0; j < cnt; ++j) {
      const double rj = r[j];
      if (!pb.selection.Uses(b0 + j)) {
        sw[j] = 0.0;
        continue;
      }
      if (!std::isfinite(rj) || !(norm[j] > 0)) {
        ne.finite = false;
        sw[j] = 0.0;
        norm[j] = 1.0;
        continue;
      }
      double rho, drho;
      if (pb.loss == LossFunction::kSquared) {
        rho = rj * rj;
        drho = 1.0;
      } else {
        EvaluateLoss(pb.loss, pb.loss_scale_nT, rj * rj, &rho, &drho);
      }
      ne.cost += 0.5 * rho;
      ne.sum_weight += drho;
      ne.sum_weighted_r2 += drho * rj * rj;
      ++ne.count;
      sw[j] = std::sqrt(drho);
    }
    if (!with_jacobian) continue;
    // n = v/|v|, w = Aᵀn; rows wᵀ = nᵀA.
    auto w = wt.topRows(cnt);
    w.noalias() = (v.array().colwise() / norm.head(cnt)).matrix() * a_mat;
    const auto v0 = v.col(0).array(), v1 = v.col(1).array(), v2 = v.col(2).array();
    const auto w0 = w.col(0).array(), w1 = w.col(1).array(), w2 = w.col(2).array();
    const auto s = sw.head(cnt);
    row1.head(cnt) = sr * v0 + cr * v1;
    row2.head(cnt) = sl * v0 + sp * cl * v1 + cp * cl * v2;
    // w' = D⁻¹w for the offset-like parameters (bias, S, τ); w itself without temperature.
    if (temp) wd_t.topRows(cnt) = (w.array() * dinv_t.topRows(cnt).array()).matrix();
    const auto wd = temp ? wd_t.topRows(cnt) : wt.topRows(cnt);
    if (shift && k > 0)
      sud_t.topRows(cnt).noalias() = udot_sh.leftCols(cnt).transpose() * s_mat.transpose();
    for (int jj = 0; jj < p; ++jj) {
      const int j = pb.free[static_cast<std::size_t>(jj)];
      auto col = block.col(jj).head(cnt).array();
      switch (j) {
        case param::kA:
          col = -s * w0 * v0;
          break;
        case param::kB:
          col = -s * w1 * row1.head(cnt);
          break;
        case param::kC:
          col = -s * w2 * row2.head(cnt);
          break;
        case param::kRho:
          col = -s * w1 * (model.b * (cr * v0 - sr * v1));
          break;
        case param::kPhi:
          col = -s * w2 * (model.c * (cp * cl * v1 - sp * cl * v2));
          break;
        case param::kLambda:
          col = -s * w2 * (model.c * (cl * v0 - sp * sl * v1 - cp * sl * v2));
          break;
        case param::kBiasX:
          col = -s * wd.col(0).array();
          break;
        case param::kBiasY:
          col = -s * wd.col(1).array();
          break;
        case param::kBiasZ:
          col = -s * wd.col(2).array();
          break;
        default:
          if (j >= NumParameters(k)) {
            const int t = j - NumParameters(k);
            if (t == 0) {
              col = -s;           // ∂r/∂R
            } else if (t == 1) {  // ∂r/∂τ = w'ᵀ·S·u̇
              const auto sud = sud_t.topRows(cnt).array();
              col = s * (wd.col(0).array() * sud.col(0) + wd.col(1).array() * sud.col(1) +
                         wd.col(2).array() * sud.col(2));
              if (temp) {  // θ(t − τ) moves D too: + Σ_a w'_a·z'_a·k_a·θ̇
                const auto theta_dot =
                    udot_sh.row(pb.terms.temperature_channel).head(cnt).transpose().array();
                for (int a = 0; a < 3; ++a) {
                  col += s * wd.col(a).array() * z.col(a).array() *
                         (tv.temperature_scale_per_degC[a] * theta_dot);
                }
              }
            } else {  // ∂r/∂k_a = −w'_a·z'_a·(θ − θ₀)
              const int a = t - 2;
              col = -s * wd.col(a).array() * z.col(a).array() * dtheta.head(cnt);
            }
          } else {
            const int ch = (j - param::kFirstS) / 3, axis = (j - param::kFirstS) % 3;
            if (shift) {
              col = -s * wd.col(axis).array() * u_sh.row(ch).head(cnt).transpose().array();
            } else {
              const auto u = d.aux.row(ch).segment(b0, cnt).transpose().array();
              col = -s * wd.col(axis).array() * u;
            }
          }
      }
    }
    auto bl = block.topRows(cnt);
    ne.jtj.selfadjointView<Eigen::Lower>().rankUpdate(bl.transpose());
    ne.jtr.noalias() += bl.transpose() * (s * r.head(cnt)).matrix();
  }
}

// The AVX2 kernel reads the free indices in SensorModel::Pack order.
static_assert(param::kA == 0 && param::kB == 1 && param::kC == 2 && param::kRho == 3 &&
              param::kPhi == 4 && param::kLambda == 5 && param::kBiasX == 6 && param::kBiasY == 7 &&
              param::kBiasZ == 8 && param::kFirstS == 9);

struct LossContext {
  LossFunction loss;
  double scale_nT;
};

void EvaluateLossFor(const void* context, double r2, double* rho, double* drho) {
  const auto* c = static_cast<const LossContext*>(context);
  EvaluateLoss(c->loss, c->scale_nT, r2, rho, drho);
}

// The same sums as AccumulateRange by the AVX2 kernel (normal_equations_avx2.h): the data, the
// model and the problem as plain arrays. Problems without model terms only (UseAvx2): the term
// values are not read.
void AccumulateRangeAvx2(const Problem& pb, const SensorModel& model, double reference_nT,
                         const TermValues& /*terms*/, bool with_jacobian, Eigen::Index begin,
                         Eigen::Index end, NormalEquations* out) {
  const DatasetView& d = *pb.data;
  const int p = static_cast<int>(pb.free.size());
  RawAccumulation in;
  in.n = end - begin;
  in.raw_nT = d.raw_nT.data() + begin * d.raw_nT.outerStride();
  in.raw_axis_stride = d.raw_nT.innerStride();
  in.raw_sample_stride = d.raw_nT.outerStride();
  in.num_channels = d.num_channels();
  if (in.num_channels > 0) {
    in.aux = d.aux.data() + begin * d.aux.outerStride();
    in.aux_channel_stride = d.aux.innerStride();
    in.aux_sample_stride = d.aux.outerStride();
  }
  if (d.has_reference() && !pb.unknown_reference) {
    in.ref_nT = d.ref_nT.data() + begin * d.ref_nT.innerStride();
    in.ref_stride = d.ref_nT.innerStride();
  }
  in.reference_nT = reference_nT;
  const Eigen::Matrix3d a_mat = model.Correction();
  std::memcpy(in.correction, a_mat.data(), sizeof in.correction);
  for (int a = 0; a < 3; ++a) in.bias_nT[a] = model.bias_nT[a];
  in.s_nT_per_unit = model.s_nT_per_unit.data();
  in.b = model.b;
  in.c = model.c;
  in.sin_rho = std::sin(model.rho);
  in.cos_rho = std::cos(model.rho);
  in.sin_phi = std::sin(model.phi);
  in.cos_phi = std::cos(model.phi);
  in.sin_lambda = std::sin(model.lambda);
  in.cos_lambda = std::cos(model.lambda);
  in.free = pb.free.data();
  in.num_free = p;
  in.selection_block_length = pb.selection.block_length;
  in.selection_offset = pb.selection.offset + begin;
  in.selection_parity = pb.selection.parity;
  const LossContext loss{pb.loss, pb.loss_scale_nT};
  in.squared_loss = pb.loss == LossFunction::kSquared;
  in.evaluate_loss = EvaluateLossFor;
  in.loss_context = &loss;
  in.with_jacobian = with_jacobian;

  out->jtj.setZero(p, p);
  out->jtr.setZero(p);
  RawNormalEquations raw;
  raw.jtj = out->jtj.data();
  raw.jtr = out->jtr.data();
  AccumulateAvx2(in, &raw);
  out->cost = raw.cost;
  out->sum_weight = raw.sum_weight;
  out->sum_weighted_r2 = raw.sum_weighted_r2;
  out->count = raw.count;
  out->finite = raw.finite;
}

bool Avx2DisabledByEnvironment() {
  const char* v = std::getenv("MAGCAL_DISABLE_AVX2");
  return v != nullptr && v[0] != '\0' && std::strcmp(v, "0") != 0;
}

bool UseAvx2(const Problem& pb) {
  const bool terms = pb.terms.any();
  switch (pb.kernel) {
    case KernelChoice::kPortable:
      return false;
    case KernelChoice::kAvx2:
      if (terms || !Avx2KernelSupported()) {
        throw std::logic_error(terms ? "the AVX2 kernel has no model terms"
                                     : "this CPU does not run the AVX2 kernel");
      }
      return true;
    case KernelChoice::kAuto:
      break;
  }
  return !terms && Avx2KernelSelected();
}

}  // namespace

bool Avx2KernelSelected() { return Avx2KernelSupported() && !Avx2DisabledByEnvironment(); }

NormalEquations Accumulate(const Problem& problem, const SensorModel& model, double reference_nT,
                           bool with_jacobian, const TermValues& terms) {
  const Eigen::Index n = problem.data->size();
  // Decided once per call, before any thread starts (the environment is read here only).
  const auto range = UseAvx2(problem) ? AccumulateRangeAvx2 : AccumulateRange;
  const int threads = static_cast<int>(
      std::max<Eigen::Index>(1, std::min<Eigen::Index>(problem.num_threads, n / 4096 + 1)));
  std::vector<NormalEquations> parts(static_cast<std::size_t>(threads));
  if (threads == 1) {
    range(problem, model, reference_nT, terms, with_jacobian, 0, n, &parts[0]);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(static_cast<std::size_t>(threads));
    for (int t = 0; t < threads; ++t) {
      const Eigen::Index begin = n * t / threads;
      const Eigen::Index end = n * (t + 1) / threads;
      pool.emplace_back(range, std::cref(problem), std::cref(model), reference_nT, std::cref(terms),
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

Eigen::MatrixXd FreeCovariance(const Eigen::MatrixXd& jtj, double sum_weight,
                               double sum_weighted_r2, double* condition) {
  const int p = static_cast<int>(jtj.rows());
  const Eigen::VectorXd d_inv = jtj.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd hs = d_inv.asDiagonal() * jtj * d_inv.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(hs);
  const Eigen::VectorXd ev = eig.eigenvalues();
  if (condition != nullptr) {
    *condition = ev[0] > 0 ? ev[p - 1] / ev[0] : std::numeric_limits<double>::infinity();
  }
  const double dof = sum_weight - p;
  const double sigma2 = dof > 0 ? sum_weighted_r2 / dof : 0.0;
  Eigen::VectorXd ev_inv(p);
  for (int j = 0; j < p; ++j) ev_inv[j] = ev[j] > 0 ? 1.0 / ev[j] : 0.0;
  return sigma2 * d_inv.asDiagonal() * eig.eigenvectors() * ev_inv.asDiagonal() *
         eig.eigenvectors().transpose() * d_inv.asDiagonal();
}

}  // namespace magcal::estimation_detail
