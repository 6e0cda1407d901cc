// The fit from chunked partial sums equals the in-memory Calibrate() on the concatenated data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/partial_sums.h"
#include "magcal/sim/simulator.h"
#include "test_helpers.h"

namespace magcal {
namespace {

/// Chunk boundaries: `sizes` samples each, the last chunk taking the rest.
std::vector<Dataset> Chunk(const Dataset& d, const std::vector<Eigen::Index>& sizes) {
  std::vector<Dataset> out;
  Eigen::Index begin = 0;
  for (Eigen::Index s : sizes) {
    out.push_back(d.Slice(begin, s));
    begin += s;
  }
  out.push_back(d.Slice(begin, d.size() - begin));
  return out;
}

/// The sums over chunks, each serialised and read back (as if sent from another process), and
/// reduced as a tree from the last chunk to the first (not in sample order).
SumFunction ChunkedSums(const std::vector<Dataset>& chunks) {
  return [&chunks](const SumRequest& request) {
    const SumRequest req = SumRequest::FromVector(request.ToVector());
    std::vector<PartialSums> level;
    Eigen::Index offset = 0;
    for (const Dataset& c : chunks) {
      level.push_back(PartialSums::FromVector(AccumulateChunk(c, offset, req).ToVector()));
      offset += c.size();
    }
    std::reverse(level.begin(), level.end());
    while (level.size() > 1) {
      std::vector<PartialSums> next;
      for (std::size_t i = 0; i < level.size(); i += 2) {
        next.push_back(level[i]);
        if (i + 1 < level.size()) next.back() += level[i + 1];
      }
      level = std::move(next);
    }
    return level[0];
  };
}

void ExpectSameFit(const FitResult& a, const FitResult& b, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(a.summary.status, b.summary.status) << b.summary.message;
  EXPECT_EQ(a.summary.iterations, b.summary.iterations)
      << a.summary.message << " / " << b.summary.message;
  const Eigen::VectorXd pa = a.model.Pack(), pb = b.model.Pack();
  ASSERT_EQ(pa.size(), pb.size());
  for (Eigen::Index j = 0; j < pa.size(); ++j) {
    EXPECT_LE(std::abs(pa[j] - pb[j]), 1e-9 * std::abs(pa[j])) << a.parameter_names[j];
    EXPECT_LE(std::abs(a.sigma[j] - b.sigma[j]), 1e-7 * a.sigma[j]) << a.parameter_names[j];
  }
  EXPECT_LE(std::abs(a.reference_nT - b.reference_nT), 1e-9 * a.reference_nT);
  EXPECT_NEAR(a.rmse_after_nT, b.rmse_after_nT, 1e-9 * a.rmse_after_nT);
  EXPECT_NEAR(a.rmse_before_nT, b.rmse_before_nT, 1e-9 * a.rmse_before_nT);
  EXPECT_NEAR(a.bic, b.bic, 1e-9 * std::abs(a.bic));
  EXPECT_EQ(a.num_samples, b.num_samples);
  EXPECT_EQ(a.outliers, b.outliers);
  // The model-term checks (time shift or temperature scale suspected) need neighbouring samples:
  // the in-memory fit (a) makes them, the fit from sums (b) cannot.
  std::multiset<std::string> ca, cb;
  for (const Diagnostic& d : a.diagnostics) {
    if (d.code != "time_shift_suspected" && d.code != "temperature_scale_suspected")
      ca.insert(d.code);
  }
  for (const Diagnostic& d : b.diagnostics) cb.insert(d.code);
  EXPECT_EQ(ca, cb);
}

class PartialSumsFit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::PassConfig cfg;
    cfg.duration_s = 6000.0;
    pass_ = new sim::SimulatedPass(sim::SimulatePass(cfg));
  }
  static void TearDownTestSuite() { delete pass_; }
  static sim::SimulatedPass* pass_;
};
sim::SimulatedPass* PartialSumsFit::pass_ = nullptr;

const std::vector<std::vector<Eigen::Index>> kChunkings = {
    {}, {1000, 2000}, {1, 777, 3, 1500, 0, 2222}};

TEST_F(PartialSumsFit, EveryLevelAndChunkingEqualsInMemoryFit) {
  for (ModelLevel level :
       {ModelLevel::kBias, ModelLevel::kBiasScale, ModelLevel::kConstant, ModelLevel::kFull}) {
    FitOptions o;
    o.level = level;
    const FitResult mem = Calibrate(pass_->data, o);
    ASSERT_TRUE(mem.summary.IsUsable());
    for (const auto& sizes : kChunkings) {
      const std::vector<Dataset> chunks = Chunk(pass_->data, sizes);
      const FitResult dist = CalibrateFromSums(ChunkedSums(chunks), pass_->data.aux_names, o);
      ExpectSameFit(
          mem, dist,
          std::string(ToString(level)) + ", " + std::to_string(chunks.size()) + " chunks");
    }
  }
}

TEST_F(PartialSumsFit, RobustLossWithOutliersAndAutomaticScaleEqualsInMemoryFit) {
  // Outliers make the robust path re-estimate the loss scale from the median of the residuals.
  Dataset d = pass_->data;
  std::mt19937 rng(7);
  std::uniform_int_distribution<Eigen::Index> pick(0, d.size() - 1);
  for (int i = 0; i < 120; ++i) d.raw_nT.col(pick(rng)) += Eigen::Vector3d(4000, -3000, 2500);
  for (LossFunction loss : {LossFunction::kHuber, LossFunction::kCauchy}) {
    FitOptions o;
    o.loss = loss;
    const FitResult mem = Calibrate(d, o);
    ASSERT_TRUE(mem.summary.IsUsable());
    ASSERT_FALSE(mem.outliers.empty());
    for (const auto& sizes : kChunkings) {
      const std::vector<Dataset> chunks = Chunk(d, sizes);
      ExpectSameFit(mem, CalibrateFromSums(ChunkedSums(chunks), d.aux_names, o),
                    std::string(ToString(loss)) + ", " + std::to_string(chunks.size()) + " chunks");
    }
  }
}

TEST_F(PartialSumsFit, EveryLevelWithHoldoutFromSumsEqualsCompareModelLevels) {
  for (LossFunction loss : {LossFunction::kSquared, LossFunction::kHuber}) {
    FitOptions o;
    o.loss = loss;
    const std::vector<FitResult> mem = CompareModelLevels(pass_->data, o);
    ASSERT_EQ(mem.size(), 4u);
    for (const auto& sizes : kChunkings) {
      const std::vector<Dataset> chunks = Chunk(pass_->data, sizes);
      const std::vector<FitResult> dist =
          CompareModelLevelsFromSums(ChunkedSums(chunks), pass_->data.aux_names, o);
      ASSERT_EQ(dist.size(), mem.size());
      for (std::size_t l = 0; l < mem.size(); ++l) {
        const std::string what = std::string(ToString(mem[l].level)) + ", " +
                                 std::string(ToString(loss)) + ", " +
                                 std::to_string(chunks.size()) + " chunks";
        ExpectSameFit(mem[l], dist[l], what);
        ASSERT_TRUE(std::isfinite(mem[l].holdout_rmse_nT)) << what;
        EXPECT_NEAR(dist[l].holdout_rmse_nT, mem[l].holdout_rmse_nT, 1e-9 * mem[l].holdout_rmse_nT)
            << what;
      }
    }
  }
}

/// The samples of the blocks of `block` consecutive samples with index % 2 == parity.
Dataset Fold(const Dataset& d, Eigen::Index block, int parity) {
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if ((i / block) % 2 == parity) idx.push_back(i);
  }
  Dataset f = d;
  f.raw_nT = d.raw_nT(Eigen::all, idx);
  f.aux = d.aux(Eigen::all, idx);
  f.ref_nT = d.ref_nT(idx);
  f.time_s = d.time_s(idx);
  return f;
}

TEST_F(PartialSumsFit, HoldoutRmseIsTheOtherFoldsResidualOfEachFoldsFit) {
  // Independently of the sums: each fold's blocks copied into a data set of their own, fitted,
  // and its model's magnitude residuals taken on the other fold.
  const Dataset& d = pass_->data;
  const Eigen::Index block = (d.size() + 9) / 10;
  const std::vector<FitResult> ladder = CompareModelLevels(d, {});
  for (const FitResult& level : ladder) {
    FitOptions o;
    o.level = level.level;
    double ss = 0.0;
    Eigen::Index n = 0;
    for (int parity = 0; parity < 2; ++parity) {
      const FitResult fold = Calibrate(Fold(d, block, parity), o);
      ASSERT_TRUE(fold.summary.IsUsable());
      const Eigen::VectorXd r = MagnitudeResiduals(fold.model, Fold(d, block, 1 - parity));
      ss += r.squaredNorm();
      n += r.size();
    }
    EXPECT_NEAR(level.holdout_rmse_nT, std::sqrt(ss / static_cast<double>(n)),
                1e-9 * level.holdout_rmse_nT)
        << ToString(level.level);
  }
}

/// Staged options: a prior (shifted from the truth) with the shape and bias held, one S
/// coefficient fixed at a value; and, with an unknown reference, only the scale held.
std::vector<FitOptions> StagedOptions(const sim::SimulatedPass& pass) {
  SensorModel prior = pass.truth;
  prior.bias_nT += Eigen::Vector3d(40.0, -25.0, 10.0);
  FitOptions only_s;
  only_s.prior = prior;
  only_s.hold = ParseParameterGroups("shape,bias");
  only_s.fixed.push_back({"s_y_" + pass.data.aux_names[1], 123.0});
  FitOptions unknown = only_s;
  unknown.reference = ReferenceMode::kUnknownConstant;
  unknown.level = ModelLevel::kConstant;
  unknown.hold = ParseParameterGroups("scale");
  unknown.fixed.clear();
  unknown.loss = LossFunction::kHuber;
  return {only_s, unknown};
}

TEST_F(PartialSumsFit, PriorHeldAndFixedParametersEqualInMemoryFit) {
  for (const FitOptions& o : StagedOptions(*pass_)) {
    const FitResult mem = Calibrate(pass_->data, o);
    ASSERT_TRUE(mem.summary.IsUsable()) << mem.summary.message;
    // Held values are the prior's (or the fixed value) exactly, and not estimated.
    const Eigen::VectorXd held = o.prior->Pack(), got = mem.model.Pack();
    for (std::size_t j = 0; j < mem.estimated.size(); ++j) {
      if (mem.estimated[j]) continue;
      const bool fixed = !o.fixed.empty() && mem.parameter_names[j] == o.fixed[0].name;
      const double want = fixed ? *o.fixed[0].value : held[static_cast<Eigen::Index>(j)];
      EXPECT_EQ(got[static_cast<Eigen::Index>(j)], want) << mem.parameter_names[j];
      EXPECT_EQ(mem.sigma[static_cast<Eigen::Index>(j)], 0.0) << mem.parameter_names[j];
    }
    for (const auto& sizes : kChunkings) {
      const std::vector<Dataset> chunks = Chunk(pass_->data, sizes);
      ExpectSameFit(
          mem, CalibrateFromSums(ChunkedSums(chunks), pass_->data.aux_names, o),
          std::string(ToString(o.reference)) + ", " + std::to_string(chunks.size()) + " chunks");
    }
  }
}

TEST_F(PartialSumsFit, ModelTermsAreRefusedWithTheReason) {
  FitOptions shift;
  shift.estimate_time_shift = true;
  const std::vector<Dataset> chunks = Chunk(pass_->data, {1000});
  try {
    CalibrateFromSums(ChunkedSums(chunks), pass_->data.aux_names, shift);
    FAIL() << "a time shift was fitted from sums";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("neighbouring samples that cross chunk boundaries"),
              std::string::npos)
        << e.what();
  }
  FitOptions temp;
  temp.estimate_temperature_scale = true;
  temp.temperature_channel = pass_->data.aux_names[0];
  EXPECT_THROW(CalibrateFromSums(ChunkedSums(chunks), pass_->data.aux_names, temp), InputError);
}

TEST(PartialSums, UnknownConstantReferenceEqualsInMemoryFit) {
  sim::PassConfig cfg;
  cfg.duration_s = 6000.0;
  Dataset d = sim::SimulatePass(cfg, testing_support::GroundField).data;  // |B| constant
  d.ref_nT.resize(0);
  for (ModelLevel level : {ModelLevel::kBias, ModelLevel::kConstant}) {
    FitOptions o;
    o.level = level;
    o.reference = ReferenceMode::kUnknownConstant;
    const FitResult mem = Calibrate(d, o);
    const std::vector<Dataset> chunks = Chunk(d, kChunkings[2]);
    ExpectSameFit(mem, CalibrateFromSums(ChunkedSums(chunks), d.aux_names, o),
                  std::string(ToString(level)));
  }
}

TEST_F(PartialSumsFit, ThreadsInsideAChunkGiveTheSameSums) {
  SumRequest req;
  req.pass = SumPass::kNormal;
  req.num_channels = pass_->data.num_channels();
  req.x = Eigen::VectorXd::Zero(NumParameters(req.num_channels) + 1);
  req.x.head(NumParameters(req.num_channels)) = pass_->truth.Pack();
  for (int j = 0; j < NumParameters(req.num_channels); ++j) req.free.push_back(j);
  const PartialSums one = AccumulateChunk(pass_->data, 0, req, 1);
  const PartialSums two = AccumulateChunk(pass_->data, 0, req, 2);
  EXPECT_EQ(one.count, pass_->data.size());
  EXPECT_TRUE(one.jtj.isApprox(two.jtj, 1e-12));
  EXPECT_NEAR(one.cost, two.cost, 1e-12 * one.cost);
}

// The data pass's channel moments, with and without a hold-out selection and over a number of
// samples that is no multiple of any block size, equal the two-pass mean and comoment
// computed directly from the selected samples.
TEST(PartialSums, DataPassChannelMomentsEqualTheDirectOnes) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Index n = 1001;
  Dataset d;
  d.raw_nT = Eigen::Matrix3Xd::Random(3, n) * 30000.0;
  d.aux.resize(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    d.aux(0, i) = 2.0 + g(rng);
    d.aux(1, i) = 0.5 * d.aux(0, i) + 0.1 * g(rng);  // correlated with the first
    d.aux(2, i) = -1.0 + 3.0 * g(rng);
  }
  d.aux_names = {"a", "b", "c"};
  d.ref_nT = Eigen::VectorXd::Constant(n, 45000.0);
  for (Eigen::Index block : {Eigen::Index{0}, Eigen::Index{37}}) {
    SumRequest req;
    req.pass = SumPass::kData;
    req.num_channels = 3;
    req.block_length = block;
    req.parity = 1;
    const PartialSums s = AccumulateChunk(d, 0, req);
    std::vector<Eigen::Index> used;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (block == 0 || (i / block) % 2 == 1) used.push_back(i);
    }
    ASSERT_EQ(s.count, static_cast<Eigen::Index>(used.size()));
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (Eigen::Index i : used) mean += d.aux.col(i);
    mean /= static_cast<double>(used.size());
    Eigen::Matrix3d comoment = Eigen::Matrix3d::Zero();
    for (Eigen::Index i : used) {
      comoment += (d.aux.col(i) - mean) * (d.aux.col(i) - mean).transpose();
    }
    EXPECT_TRUE(s.channel_mean.isApprox(mean, 1e-12)) << "block " << block;
    EXPECT_TRUE(s.channel_comoment.isApprox(comoment, 1e-12)) << "block " << block;
    EXPECT_EQ(s.channel_comoment, s.channel_comoment.transpose());
  }
}

TEST(PartialSums, SerialisationRoundTripsAndRefusesDamage) {
  SumRequest req;
  req.pass = SumPass::kFinal;
  req.num_channels = 2;
  req.x = Eigen::VectorXd::LinSpaced(16, 1.0, 2.0);
  req.free = {0, 3, 15};
  req.stride = 7;
  req.block_length = 11;
  req.parity = 1;
  const SumRequest back = SumRequest::FromVector(req.ToVector());
  EXPECT_EQ(back.pass, req.pass);
  EXPECT_EQ(back.x, req.x);
  EXPECT_EQ(back.free, req.free);
  EXPECT_EQ(back.stride, 7);
  EXPECT_EQ(back.parity, 1);
  PartialSums s;
  s.pass = SumPass::kFinal;
  s.num_channels = 2;
  s.outliers = {3, 99};
  s.ss_all = 12.5;
  s.coverage = Eigen::VectorXd::Zero(85);
  const Eigen::VectorXd v = s.ToVector();
  const PartialSums t = PartialSums::FromVector(v);
  EXPECT_EQ(t.outliers, s.outliers);
  EXPECT_EQ(t.ss_all, 12.5);
  EXPECT_THROW(PartialSums::FromVector(v.head(v.size() - 1)), InputError);
  EXPECT_THROW(SumRequest::FromVector(v), InputError);  // sums are not a request
  PartialSums other = s;
  other.pass = SumPass::kNormal;
  EXPECT_THROW(s += other, InputError);
}

TEST(PartialSums, ChunkWithWrongChannelsOrNoReferenceIsRefused) {
  const sim::SimulatedPass pass = sim::SimulatePass({});
  SumRequest req;
  req.num_channels = pass.data.num_channels() + 1;
  EXPECT_THROW(AccumulateChunk(pass.data, 0, req), InputError);
  req.num_channels = pass.data.num_channels();
  Dataset no_ref = pass.data;
  no_ref.ref_nT.resize(0);
  EXPECT_THROW(AccumulateChunk(no_ref, 0, req), InputError);
  req.reference = ReferenceMode::kUnknownConstant;
  EXPECT_NO_THROW(AccumulateChunk(no_ref, 0, req));
  // A chunk's values are checked by its first pass (kData), naming the sample.
  Dataset bad = pass.data;
  bad.raw_nT(1, 41) = std::nan("");
  try {
    AccumulateChunk(bad, 0, req);
    ADD_FAILURE() << "a non-finite value was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sample 42"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace magcal
