// The binned fit's problem, its block normal equations and its closed-form start.
#include "binned_problem.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "magcal/core/error.h"
#include "magcal/estimation/closed_form.h"
#include "normal_equations.h"
#include "parameters.h"

namespace magcal::estimation_detail {
namespace {

bool InGroup(const ParameterGroups& g, int j, int np) {
  if (j >= np) return false;  // R is shared
  if (j <= param::kC) return g.scale;
  if (j <= param::kLambda) return g.angles;
  if (j <= param::kBiasZ) return g.bias;
  return g.channels;
}

Dataset Gather(const Dataset& data, const std::vector<Eigen::Index>& idx) {
  const Eigen::Index m = static_cast<Eigen::Index>(idx.size());
  Dataset out;
  out.source = data.source;
  out.aux_names = data.aux_names;
  out.raw_nT.resize(3, m);
  out.aux.resize(data.num_channels(), m);
  if (data.time_s.size() == data.size()) out.time_s.resize(m);
  if (data.has_reference()) out.ref_nT.resize(m);
  for (Eigen::Index c = 0; c < m; ++c) {
    const Eigen::Index i = idx[static_cast<std::size_t>(c)];
    out.raw_nT.col(c) = data.raw_nT.col(i);
    if (data.num_channels() > 0) out.aux.col(c) = data.aux.col(i);
    if (out.time_s.size() > 0) out.time_s[c] = data.time_s[i];
    if (out.ref_nT.size() > 0) out.ref_nT[c] = data.ref_nT[i];
  }
  return out;
}

}  // namespace

Eigen::VectorXd BinnedState::BinExt(const BinnedProblem& pb, int j) const {
  Eigen::VectorXd ext = shared_ext;
  const Eigen::VectorXd& own = local[static_cast<std::size_t>(j)];
  for (std::size_t c = 0; c < pb.local.size(); ++c) {
    ext[pb.free[static_cast<std::size_t>(pb.local[c])]] = own[static_cast<Eigen::Index>(c)];
  }
  return ext;
}

BinnedProblem MakeBinnedProblem(const Dataset& data, const BinAssignment& bins,
                                const BinnedFitOptions& options) {
  if (static_cast<Eigen::Index>(bins.bin_of.size()) != data.size()) {
    throw InputError("the bin assignment has " + std::to_string(bins.bin_of.size()) +
                         " entries for " + std::to_string(data.size()) + " samples",
                     data.source);
  }
  BinnedProblem pb;
  pb.k = data.num_channels();
  pb.np = NumParameters(pb.k);
  pb.unknown_reference = options.fit.reference == ReferenceMode::kUnknownConstant;
  pb.loss = options.fit.loss;
  pb.loss_scale_nT = options.fit.loss_scale_nT;
  pb.num_threads = options.fit.num_threads;
  pb.free = LevelParameters(options.fit.level, pb.k, pb.unknown_reference);
  for (std::size_t c = 0; c < pb.free.size(); ++c) {
    (InGroup(options.per_bin, pb.free[c], pb.np) ? pb.local : pb.shared)
        .push_back(static_cast<int>(c));
  }
  if (pb.local.empty()) {
    throw InputError("none of the per-bin groups (" + ToString(options.per_bin) +
                         ") is estimated at level '" + std::string(ToString(options.fit.level)) +
                         "': the bins would have no parameters of their own",
                     data.source);
  }
  std::vector<std::vector<Eigen::Index>> members(bins.bins.size());
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    const int b = bins.bin_of[static_cast<std::size_t>(i)];
    if (b < 0) continue;
    if (b >= bins.num_bins()) {
      throw InputError("sample " + std::to_string(i + 1) + " is in bin " + std::to_string(b) +
                           " of " + std::to_string(bins.num_bins()),
                       data.source);
    }
    members[static_cast<std::size_t>(b)].push_back(i);
  }
  for (const auto& m : members) pb.bin_data.push_back(Gather(data, m));
  pb.index = std::move(members);
  return pb;
}

BlockNormal AccumulateBinned(const BinnedProblem& pb, const BinnedState& state,
                             bool with_jacobian) {
  const int ps = static_cast<int>(pb.shared.size()), pl = static_cast<int>(pb.local.size());
  BlockNormal out;
  out.hss = Eigen::MatrixXd::Zero(ps, ps);
  out.gs = Eigen::VectorXd::Zero(ps);
  for (int j = 0; j < pb.num_bins(); ++j) {
    Problem problem;
    problem.data = &pb.bin_data[static_cast<std::size_t>(j)];
    problem.free = pb.free;
    problem.unknown_reference = pb.unknown_reference;
    problem.loss = pb.loss;
    problem.loss_scale_nT = pb.loss_scale_nT;
    problem.num_threads = pb.num_threads;
    const Eigen::VectorXd ext = state.BinExt(pb, j);
    const NormalEquations ne = Accumulate(problem, SensorModel::Unpack(ext.head(pb.np)),
                                          ext[pb.np], with_jacobian);
    out.cost += ne.cost;
    out.sum_weight += ne.sum_weight;
    out.sum_weighted_r2 += ne.sum_weighted_r2;
    out.count += ne.count;
    out.finite = out.finite && ne.finite;
    if (!with_jacobian) continue;
    Eigen::MatrixXd hll(pl, pl), hls(pl, ps);
    Eigen::VectorXd gl(pl);
    for (int a = 0; a < pl; ++a) {
      const int fa = pb.local[static_cast<std::size_t>(a)];
      gl[a] = ne.jtr[fa];
      for (int b = 0; b < pl; ++b) hll(a, b) = ne.jtj(fa, pb.local[static_cast<std::size_t>(b)]);
      for (int b = 0; b < ps; ++b) hls(a, b) = ne.jtj(fa, pb.shared[static_cast<std::size_t>(b)]);
    }
    for (int a = 0; a < ps; ++a) {
      const int fa = pb.shared[static_cast<std::size_t>(a)];
      out.gs[a] += ne.jtr[fa];
      for (int b = 0; b < ps; ++b) {
        out.hss(a, b) += ne.jtj(fa, pb.shared[static_cast<std::size_t>(b)]);
      }
    }
    out.hll.push_back(std::move(hll));
    out.hls.push_back(std::move(hls));
    out.gl.push_back(std::move(gl));
  }
  return out;
}

BinnedState BinnedStart(const BinnedProblem& pb, const FitOptions& options,
                        std::vector<std::string>* notes) {
  const int b = pb.num_bins();
  std::vector<Eigen::VectorXd> ext(static_cast<std::size_t>(b));
  std::vector<bool> ok(static_cast<std::size_t>(b), false);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(pb.np + 1);
  double weight = 0.0;
  for (int j = 0; j < b; ++j) {
    const Dataset& d = pb.bin_data[static_cast<std::size_t>(j)];
    const ClosedFormResult cf = ClosedFormStart(d, options.level, options.reference);
    if (!cf.ok) {
      notes->push_back("bin " + std::to_string(j + 1) + ": " + cf.message);
      continue;
    }
    Eigen::VectorXd e(pb.np + 1);
    e.head(pb.np) = cf.model.Pack();
    e[pb.np] = cf.reference_nT;
    const double w = static_cast<double>(d.size());
    mean += w * e;
    weight += w;
    ext[static_cast<std::size_t>(j)] = e;
    ok[static_cast<std::size_t>(j)] = true;
  }
  BinnedState st;
  if (weight > 0) {
    st.shared_ext = mean / weight;
  } else {
    st.shared_ext = Eigen::VectorXd::Zero(pb.np + 1);
    st.shared_ext.head(pb.np) = SensorModel::Identity(pb.k).Pack();
  }
  if (pb.unknown_reference) st.shared_ext[param::kA] = 1.0;
  // The channel means of each bin: a per-bin bias with shared S absorbs (S_j − S̄)·ū_j.
  auto is_local = [&](int index) {
    for (int c : pb.local) {
      if (pb.free[static_cast<std::size_t>(c)] == index) return true;
    }
    return false;
  };
  const bool shift_bias = pb.k > 0 && is_local(param::kBiasX) && !is_local(param::kFirstS);
  for (int j = 0; j < b; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    Eigen::VectorXd own = ok[jj] ? ext[jj] : st.shared_ext;
    if (ok[jj] && shift_bias) {
      const Dataset& d = pb.bin_data[jj];
      const Eigen::VectorXd ubar = d.aux.rowwise().mean();
      const SensorModel mj = SensorModel::Unpack(own.head(pb.np));
      const SensorModel ms = SensorModel::Unpack(st.shared_ext.head(pb.np));
      own.segment(param::kBiasX, 3) += (mj.s_nT_per_unit - ms.s_nT_per_unit) * ubar;
    }
    Eigen::VectorXd values(static_cast<Eigen::Index>(pb.local.size()));
    for (std::size_t c = 0; c < pb.local.size(); ++c) {
      values[static_cast<Eigen::Index>(c)] = own[pb.free[static_cast<std::size_t>(pb.local[c])]];
    }
    st.local.push_back(std::move(values));
  }
  return st;
}

}  // namespace magcal::estimation_detail
