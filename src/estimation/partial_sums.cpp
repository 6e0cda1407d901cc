// Sums of one chunk for each pass of the fit, their reduction and serialisation.
#include "magcal/estimation/partial_sums.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "diagnostics.h"
#include "fit_from_sums.h"
#include "magcal/core/error.h"
#include "magcal/estimation/magnitude_residual.h"
#include "normal_equations.h"

namespace magcal {
namespace {

// Flat serialisation: doubles in a fixed order (indices and counts are exact below 2^53).
class Writer {
 public:
  void Put(double v) { out_.push_back(v); }
  void Put(const Eigen::Ref<const Eigen::MatrixXd>& m) {
    Put(static_cast<double>(m.rows()));
    Put(static_cast<double>(m.cols()));
    for (Eigen::Index j = 0; j < m.cols(); ++j)
      for (Eigen::Index i = 0; i < m.rows(); ++i) Put(m(i, j));
  }
  template <typename T>
  void PutList(const std::vector<T>& v) {
    Put(static_cast<double>(v.size()));
    for (const T& x : v) Put(static_cast<double>(x));
  }
  Eigen::VectorXd Done() const {
    return Eigen::Map<const Eigen::VectorXd>(out_.data(), static_cast<Eigen::Index>(out_.size()));
  }

 private:
  std::vector<double> out_;
};

class Reader {
 public:
  explicit Reader(const Eigen::Ref<const Eigen::VectorXd>& v) : v_(v) {}
  double Get() {
    if (pos_ >= v_.size()) throw InputError("serialised partial sums are truncated");
    return v_[pos_++];
  }
  Eigen::Index GetIndex() {
    const double d = Get();
    if (!(d >= 0 && d < 9.0e15) || d != std::floor(d)) {
      throw InputError("serialised partial sums hold an invalid count");
    }
    return static_cast<Eigen::Index>(d);
  }
  Eigen::MatrixXd GetMatrix() {
    const Eigen::Index r = GetIndex(), c = GetIndex();
    if (r * c > v_.size() - pos_) throw InputError("serialised partial sums are truncated");
    Eigen::MatrixXd m(r, c);
    for (Eigen::Index j = 0; j < c; ++j)
      for (Eigen::Index i = 0; i < r; ++i) m(i, j) = Get();
    return m;
  }
  template <typename T>
  std::vector<T> GetList() {
    const Eigen::Index n = GetIndex();
    if (n > v_.size() - pos_) throw InputError("serialised partial sums are truncated");
    std::vector<T> out(static_cast<std::size_t>(n));
    for (T& x : out) x = static_cast<T>(Get());
    return out;
  }
  void ExpectEnd() const {
    if (pos_ != v_.size()) throw InputError("serialised partial sums have trailing values");
  }

 private:
  Eigen::Ref<const Eigen::VectorXd> v_;
  Eigen::Index pos_ = 0;
};

constexpr double kRequestMagic = 7301.0;
constexpr double kSumsMagic = 7302.0;

template <typename E>
E GetEnum(Reader* r, int max) {
  const double d = r->Get();
  if (!(d >= 0 && d <= max) || d != std::floor(d)) {
    throw InputError("serialised partial sums hold an invalid enumeration value");
  }
  return static_cast<E>(static_cast<int>(d));
}

estimation_detail::SampleSelection SelectionOf(const SumRequest& req, Eigen::Index offset) {
  estimation_detail::SampleSelection sel;
  sel.block_length = req.block_length;
  sel.parity = req.parity;
  sel.offset = offset;
  return sel;
}

void CheckChunkShape(const DatasetView& chunk, const SumRequest& req) {
  if (chunk.num_channels() != req.num_channels) {
    throw InputError("the chunk has " + std::to_string(chunk.num_channels()) +
                         " telemetry channels but the fit has " + std::to_string(req.num_channels),
                     std::string(chunk.source));
  }
  if (req.reference == ReferenceMode::kGiven && !chunk.has_reference() && chunk.size() > 0) {
    throw InputError(
        "the data set has no reference magnitude: give one (a constant, a column or a field "
        "model) or fit with an unknown constant reference",
        std::string(chunk.source));
  }
}

// kData: counts, Σ|raw|, ΣR² and the channel moments, two passes over the chunk (mean, then the
// centred co-moment) so that one chunk reproduces the in-memory statistics exactly.
void DataPass(const DatasetView& d, const estimation_detail::SampleSelection& sel, PartialSums* s) {
  const int k = d.num_channels();
  s->total = d.size();
  s->channel_mean = Eigen::VectorXd::Zero(k);
  s->channel_comoment = Eigen::MatrixXd::Zero(k, k);
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (!sel.Uses(i)) continue;
    ++s->count;
    s->sum_raw_norm_nT += d.raw_nT.col(i).norm();
    if (d.has_reference()) s->ref_ss += d.ref_nT[i] * d.ref_nT[i];
    if (k > 0) s->channel_mean += d.aux.col(i);
  }
  if (s->count == 0 || k == 0) return;
  s->channel_mean /= static_cast<double>(s->count);
  // The deviations 256 samples at a time, each block one rank-256 update (a matrix product)
  // instead of a rank-1 update per sample (10x the time at K = 4).
  constexpr Eigen::Index kBlock = 256;
  Eigen::MatrixXd dev(k, kBlock);
  Eigen::Index filled = 0;
  auto flush = [&] {
    s->channel_comoment.selfadjointView<Eigen::Lower>().rankUpdate(dev.leftCols(filled));
    filled = 0;
  };
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (!sel.Uses(i)) continue;
    dev.col(filled++) = d.aux.col(i) - s->channel_mean;
    if (filled == kBlock) flush();
  }
  if (filled > 0) flush();
  s->channel_comoment = s->channel_comoment.selfadjointView<Eigen::Lower>();
}

void StartSamplePass(const DatasetView& d, const estimation_detail::SampleSelection& sel,
                     Eigen::Index offset, const SumRequest& req, PartialSums* s) {
  const int k = d.num_channels();
  const Eigen::Index stride = std::max<Eigen::Index>(1, req.stride);
  const bool with_ref = req.reference == ReferenceMode::kGiven;
  std::vector<Eigen::Index> local;
  Eigen::Index rank = sel.SelectedBefore(offset);  // selected samples before this chunk
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (!sel.Uses(i)) continue;
    if (rank++ % stride == 0) local.push_back(i);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(local.size());
  s->sample_raw_nT.resize(3, m);
  s->sample_aux.resize(k, m);
  s->sample_ref_nT.resize(with_ref ? m : 0);
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Index i = local[static_cast<std::size_t>(j)];
    s->sample_index.push_back(offset + i);
    s->sample_raw_nT.col(j) = d.raw_nT.col(i);
    if (k > 0) s->sample_aux.col(j) = d.aux.col(i);
    if (with_ref) s->sample_ref_nT[j] = d.ref_nT[i];
  }
  s->count = m;
}

void ResidualSamplePass(const DatasetView& d, const estimation_detail::SampleSelection& sel,
                        Eigen::Index offset, const SumRequest& req, PartialSums* s) {
  const int np = NumParameters(req.num_channels);
  const MagnitudeResidual res(SensorModel::Unpack(req.x.head(np)));
  const bool unknown_ref = req.reference == ReferenceMode::kUnknownConstant;
  const int k = d.num_channels();
  const Eigen::Index stride = std::max<Eigen::Index>(1, req.stride);
  // First local index whose global index is a multiple of the stride.
  Eigen::Index i = (stride - offset % stride) % stride;
  Eigen::VectorXd u(k);
  for (; i < d.size(); i += stride) {
    if (!sel.Uses(i)) continue;
    const double ref = unknown_ref ? req.x[np] : d.ref_nT[i];
    const Eigen::Vector3d y = d.Raw(i);
    d.Channels(i, u.data());
    const double v = res.Evaluate(y.data(), k > 0 ? u.data() : nullptr, ref, nullptr);
    if (std::isfinite(v)) s->residuals_nT.push_back(v);
  }
  s->count = static_cast<Eigen::Index>(s->residuals_nT.size());
}

void NormalPass(const DatasetView& d, const estimation_detail::SampleSelection& sel,
                const SumRequest& req, bool with_jacobian, int num_threads, PartialSums* s) {
  const int np = NumParameters(req.num_channels);
  estimation_detail::Problem problem;
  problem.data = &d;
  problem.free = req.free;
  problem.unknown_reference = req.reference == ReferenceMode::kUnknownConstant;
  problem.loss = req.loss;
  problem.loss_scale_nT = req.loss_scale_nT;
  problem.selection = sel;
  problem.num_threads = num_threads;
  const SensorModel model = SensorModel::Unpack(req.x.head(np));
  estimation_detail::NormalEquations ne =
      estimation_detail::Accumulate(problem, model, req.x[np], with_jacobian);
  s->jtj = std::move(ne.jtj);
  s->jtr = std::move(ne.jtr);
  s->cost = ne.cost;
  s->sum_weight = ne.sum_weight;
  s->sum_weighted_r2 = ne.sum_weighted_r2;
  s->count = ne.count;
  s->finite = ne.finite;
  if (!with_jacobian) {
    s->jtj.resize(0, 0);
    s->jtr.resize(0);
  }
}

// kFinal over local samples [begin, end).
void FinalRange(const DatasetView& d, const estimation_detail::SampleSelection& sel,
                Eigen::Index offset, const SumRequest& req, Eigen::Index begin, Eigen::Index end,
                PartialSums* s) {
  const int np = NumParameters(req.num_channels);
  const SensorModel model = SensorModel::Unpack(req.x.head(np));
  const MagnitudeResidual res(model);
  const Eigen::Matrix3d a = model.Correction();
  const bool unknown_ref = req.reference == ReferenceMode::kUnknownConstant;
  const int k = d.num_channels();
  const Eigen::Index stride = std::max<Eigen::Index>(1, req.stride);
  estimation_detail::CoverageAccumulator coverage;
  Eigen::VectorXd u_buf(k);
  for (Eigen::Index i = begin; i < end; ++i) {
    if (!sel.Uses(i)) continue;
    const double ref = unknown_ref ? req.x[np] : d.ref_nT[i];
    const Eigen::Vector3d y = d.Raw(i);
    d.Channels(i, u_buf.data());
    const double* u = k > 0 ? u_buf.data() : nullptr;
    const double r = res.Evaluate(y.data(), u, ref, nullptr);
    const double before = y.norm() - (unknown_ref ? req.mean_raw_norm_nT : ref);
    s->ss_before += before * before;
    s->ref_ss += ref * ref;
    ++s->count;
    if (!std::isfinite(r)) continue;
    s->ss_all += r * r;
    if (std::abs(r) > req.outlier_limit_nT && req.outlier_limit_nT > 0) {
      s->outliers.push_back(offset + i);
    } else {
      s->ss_inliers += r * r;
      ++s->num_inliers;
    }
    if ((offset + i) % stride == 0) {
      Eigen::Vector3d z = y - model.bias_nT;
      for (int c = 0; c < k; ++c) z -= model.s_nT_per_unit.col(c) * u[c];
      coverage.Add(a.triangularView<Eigen::Lower>() * z);
    }
  }
  s->coverage = coverage.ToVector();
}

void FinalPass(const DatasetView& d, const estimation_detail::SampleSelection& sel,
               Eigen::Index offset, const SumRequest& req, int num_threads, PartialSums* s) {
  const Eigen::Index n = d.size();
  const int threads = static_cast<int>(
      std::max<Eigen::Index>(1, std::min<Eigen::Index>(num_threads, n / 4096 + 1)));
  std::vector<PartialSums> parts(static_cast<std::size_t>(threads), *s);
  if (threads == 1) {
    FinalRange(d, sel, offset, req, 0, n, &parts[0]);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back(FinalRange, std::cref(d), std::cref(sel), offset, std::cref(req),
                        n * t / threads, n * (t + 1) / threads,
                        &parts[static_cast<std::size_t>(t)]);
    }
    for (auto& th : pool) th.join();
  }
  *s = std::move(parts[0]);
  for (std::size_t t = 1; t < parts.size(); ++t) *s += parts[t];
}

void CheckRequest(const SumRequest& req) {
  if (req.num_channels < 0) throw InputError("partial sums: negative number of channels");
  if (req.pass == SumPass::kData || req.pass == SumPass::kStartSample) return;
  const int np = NumParameters(req.num_channels);
  if (req.x.size() != np + 1) {
    throw InputError("partial sums: the parameter vector has " + std::to_string(req.x.size()) +
                     " values, expected " + std::to_string(np + 1) + " (9 + 3K + 1)");
  }
  for (int j : req.free) {
    if (j < 0 || j > np) throw InputError("partial sums: a free parameter index is out of range");
  }
}

}  // namespace

Eigen::VectorXd SumRequest::ToVector() const {
  Writer w;
  w.Put(kRequestMagic);
  w.Put(static_cast<double>(pass));
  w.Put(static_cast<double>(level));
  w.Put(static_cast<double>(reference));
  w.Put(static_cast<double>(loss));
  w.Put(loss_scale_nT);
  w.Put(static_cast<double>(num_channels));
  w.Put(x);
  w.PutList(free);
  w.Put(static_cast<double>(total_samples));
  w.Put(static_cast<double>(stride));
  w.Put(outlier_limit_nT);
  w.Put(mean_raw_norm_nT);
  w.Put(static_cast<double>(block_length));
  w.Put(static_cast<double>(parity));
  w.Put(noise_variance_nT2);
  return w.Done();
}

SumRequest SumRequest::FromVector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Reader r(v);
  if (r.Get() != kRequestMagic) throw InputError("not a serialised sum request");
  SumRequest q;
  q.pass = GetEnum<SumPass>(&r, 5);
  q.level = GetEnum<ModelLevel>(&r, 3);
  q.reference = GetEnum<ReferenceMode>(&r, 1);
  q.loss = GetEnum<LossFunction>(&r, 2);
  q.loss_scale_nT = r.Get();
  q.num_channels = static_cast<int>(r.GetIndex());
  q.x = r.GetMatrix();
  q.free = r.GetList<int>();
  q.total_samples = r.GetIndex();
  q.stride = r.GetIndex();
  q.outlier_limit_nT = r.Get();
  q.mean_raw_norm_nT = r.Get();
  q.block_length = r.GetIndex();
  q.parity = static_cast<int>(r.GetIndex());
  q.noise_variance_nT2 = r.Get();
  r.ExpectEnd();
  return q;
}

PartialSums& PartialSums::operator+=(const PartialSums& o) {
  if (o.pass != pass || o.num_channels != num_channels) {
    throw InputError("partial sums of different passes or channel counts cannot be added");
  }
  switch (pass) {
    case SumPass::kData: {
      // Chan, Golub & LeVeque: pairwise update of the mean and the centred co-moment.
      if (o.count > 0 && count > 0) {
        const double na = static_cast<double>(count), nb = static_cast<double>(o.count);
        const Eigen::VectorXd delta = o.channel_mean - channel_mean;
        channel_mean += delta * (nb / (na + nb));
        channel_comoment += o.channel_comoment + delta * delta.transpose() * (na * nb / (na + nb));
      } else if (o.count > 0) {
        channel_mean = o.channel_mean;
        channel_comoment = o.channel_comoment;
      }
      total += o.total;
      sum_raw_norm_nT += o.sum_raw_norm_nT;
      ref_ss += o.ref_ss;
      break;
    }
    case SumPass::kStartSample: {
      // Concatenate, keeping the rows in global order.
      std::vector<std::pair<Eigen::Index, int>> order;
      for (std::size_t j = 0; j < sample_index.size(); ++j)
        order.emplace_back(sample_index[j], static_cast<int>(j));
      for (std::size_t j = 0; j < o.sample_index.size(); ++j)
        order.emplace_back(o.sample_index[j], -1 - static_cast<int>(j));
      std::sort(order.begin(), order.end());
      const Eigen::Index m = static_cast<Eigen::Index>(order.size());
      const bool ref = sample_ref_nT.size() > 0 || o.sample_ref_nT.size() > 0;
      if (ref && (sample_ref_nT.size() != static_cast<Eigen::Index>(sample_index.size()) ||
                  o.sample_ref_nT.size() != static_cast<Eigen::Index>(o.sample_index.size()))) {
        throw InputError("some chunks have a reference magnitude and others do not");
      }
      Eigen::Matrix3Xd raw(3, m);
      Eigen::MatrixXd aux(num_channels, m);
      Eigen::VectorXd refs(ref ? m : 0);
      std::vector<Eigen::Index> index(static_cast<std::size_t>(m));
      for (Eigen::Index j = 0; j < m; ++j) {
        const auto [gi, src] = order[static_cast<std::size_t>(j)];
        const PartialSums& from = src >= 0 ? *this : o;
        const Eigen::Index c = src >= 0 ? src : -1 - src;
        index[static_cast<std::size_t>(j)] = gi;
        raw.col(j) = from.sample_raw_nT.col(c);
        if (num_channels > 0) aux.col(j) = from.sample_aux.col(c);
        if (ref) refs[j] = from.sample_ref_nT[c];
      }
      sample_index = std::move(index);
      sample_raw_nT = std::move(raw);
      sample_aux = std::move(aux);
      sample_ref_nT = std::move(refs);
      break;
    }
    case SumPass::kResidualSample:
      residuals_nT.insert(residuals_nT.end(), o.residuals_nT.begin(), o.residuals_nT.end());
      break;
    case SumPass::kNormal:
    case SumPass::kCost:
      if (jtj.size() == 0) {
        jtj = o.jtj;
        jtr = o.jtr;
      } else if (o.jtj.size() > 0) {
        if (o.jtj.rows() != jtj.rows()) throw InputError("partial sums of different sizes");
        jtj += o.jtj;
        jtr += o.jtr;
      }
      cost += o.cost;
      sum_weight += o.sum_weight;
      sum_weighted_r2 += o.sum_weighted_r2;
      finite = finite && o.finite;
      break;
    case SumPass::kFinal:
      ss_all += o.ss_all;
      ss_inliers += o.ss_inliers;
      ss_before += o.ss_before;
      ref_ss += o.ref_ss;
      num_inliers += o.num_inliers;
      outliers.insert(outliers.end(), o.outliers.begin(), o.outliers.end());
      if (coverage.size() == 0) {
        coverage = o.coverage;
      } else if (o.coverage.size() > 0) {
        auto a = estimation_detail::CoverageAccumulator::FromVector(coverage);
        a.Merge(estimation_detail::CoverageAccumulator::FromVector(o.coverage));
        coverage = a.ToVector();
      }
      break;
  }
  count += o.count;
  return *this;
}

Eigen::VectorXd PartialSums::ToVector() const {
  Writer w;
  w.Put(kSumsMagic);
  w.Put(static_cast<double>(pass));
  w.Put(static_cast<double>(num_channels));
  w.Put(static_cast<double>(count));
  w.Put(finite ? 1.0 : 0.0);
  w.Put(static_cast<double>(total));
  w.Put(sum_raw_norm_nT);
  w.Put(channel_mean);
  w.Put(channel_comoment);
  w.PutList(sample_index);
  w.Put(sample_raw_nT);
  w.Put(sample_aux);
  w.Put(sample_ref_nT);
  w.PutList(residuals_nT);
  w.Put(jtj);
  w.Put(jtr);
  w.Put(cost);
  w.Put(sum_weight);
  w.Put(sum_weighted_r2);
  w.Put(ss_all);
  w.Put(ss_inliers);
  w.Put(ss_before);
  w.Put(ref_ss);
  w.Put(static_cast<double>(num_inliers));
  w.PutList(outliers);
  w.Put(coverage);
  return w.Done();
}

PartialSums PartialSums::FromVector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  Reader r(v);
  if (r.Get() != kSumsMagic) throw InputError("not serialised partial sums");
  PartialSums s;
  s.pass = GetEnum<SumPass>(&r, 5);
  s.num_channels = static_cast<int>(r.GetIndex());
  s.count = r.GetIndex();
  s.finite = r.Get() != 0.0;
  s.total = r.GetIndex();
  s.sum_raw_norm_nT = r.Get();
  s.channel_mean = r.GetMatrix();
  s.channel_comoment = r.GetMatrix();
  s.sample_index = r.GetList<Eigen::Index>();
  s.sample_raw_nT = r.GetMatrix();
  s.sample_aux = r.GetMatrix();
  s.sample_ref_nT = r.GetMatrix();
  s.residuals_nT = r.GetList<double>();
  s.jtj = r.GetMatrix();
  s.jtr = r.GetMatrix();
  s.cost = r.Get();
  s.sum_weight = r.Get();
  s.sum_weighted_r2 = r.Get();
  s.ss_all = r.Get();
  s.ss_inliers = r.Get();
  s.ss_before = r.Get();
  s.ref_ss = r.Get();
  s.num_inliers = r.GetIndex();
  s.outliers = r.GetList<Eigen::Index>();
  s.coverage = r.GetMatrix();
  r.ExpectEnd();
  return s;
}

PartialSums AccumulateChunk(const DatasetView& chunk, Eigen::Index offset, const SumRequest& req,
                            int num_threads) {
  if (req.pass == SumPass::kData) chunk.Validate();  // once per fit: its first pass
  if (req.noise_variance_nT2 > 0 && chunk.has_reference() && req.pass != SumPass::kData) {
    const estimation_detail::NoisyReference noisy(chunk, req.noise_variance_nT2);
    return estimation_detail::AccumulateValidatedChunk(noisy.view(), offset, req, num_threads);
  }
  return estimation_detail::AccumulateValidatedChunk(chunk, offset, req, num_threads);
}

PartialSums estimation_detail::AccumulateValidatedChunk(const DatasetView& chunk,
                                                        Eigen::Index offset, const SumRequest& req,
                                                        int num_threads) {
  CheckRequest(req);
  if (offset < 0) throw InputError("partial sums: negative chunk offset");
  PartialSums s;
  s.pass = req.pass;
  s.num_channels = req.num_channels;
  const estimation_detail::SampleSelection sel = SelectionOf(req, offset);
  switch (req.pass) {
    case SumPass::kData:
      CheckChunkShape(chunk, req);
      DataPass(chunk, sel, &s);
      break;
    case SumPass::kStartSample:
      StartSamplePass(chunk, sel, offset, req, &s);
      break;
    case SumPass::kResidualSample:
      ResidualSamplePass(chunk, sel, offset, req, &s);
      break;
    case SumPass::kNormal:
    case SumPass::kCost:
      NormalPass(chunk, sel, req, req.pass == SumPass::kNormal, num_threads, &s);
      break;
    case SumPass::kFinal:
      FinalPass(chunk, sel, offset, req, num_threads, &s);
      break;
  }
  return s;
}

FitResult CalibrateFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                            const FitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("fit options: " + why);
  return estimation_detail::FitFromSums(sums, channel_names, options, {});
}

std::vector<FitResult> CompareModelLevelsFromSums(const SumFunction& sums,
                                                  const std::vector<std::string>& channel_names,
                                                  const FitOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("fit options: " + why);
  SumRequest count_req;  // N, for the hold-out blocks
  count_req.level = options.level;
  count_req.reference = options.reference;
  count_req.num_channels = static_cast<int>(channel_names.size());
  const Eigen::Index n = sums(count_req).total;
  return estimation_detail::LevelLadder(
      options,
      [&](const FitOptions& o) {
        return estimation_detail::FitFromSums(sums, channel_names, o, {});
      },
      [&](const FitOptions& o) {
        return estimation_detail::HoldoutRmseFromSums(sums, channel_names, o, n);
      });
}

}  // namespace magcal
