// The AVX2 + FMA kernel of the normal equations against the portable (Eigen) kernel: the same
// sums to rounding, and the same whole fit. Skipped on CPUs without AVX2 and FMA.
//
// Tolerance: the kernels differ only in rounding. FMA contraction and a different order of the
// per-sample operations change each Jacobian entry by a few ulps; the sums over N samples are
// taken in different orders (4 lanes × blocks of 128 rows against Eigen's blocked products),
// with a worst-case error of about (summation depth)·ε·Σ|J_ia·J_ib| ≲ 200·1.1e-16·√(JᵀJ_aa·JᵀJ_bb)
// ≈ 2e-14·√(JᵀJ_aa·JᵀJ_bb) (Cauchy–Schwarz bounds Σ|J_ia·J_ib|) for each kernel at N ≈ 2·10⁴.
// 1e-12 of that scale leaves a margin of 25 over the worst case, while any real difference (one
// sample left out of 2·10⁴, a wrong column) is ≥ 1e-5 of it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "../../src/estimation/normal_equations.h"
#include "test_helpers.h"
#include "../../src/estimation/normal_equations_avx2.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

using estimation_detail::Accumulate;
using estimation_detail::Avx2KernelSelected;
using estimation_detail::Avx2KernelSupported;
using estimation_detail::KernelChoice;
using estimation_detail::NormalEquations;
using estimation_detail::Problem;

constexpr double kTolerance = 1e-12;  // relative to √(JᵀJ_aa·JᵀJ_bb), see the file comment

using testing_support::RandomData;
using testing_support::SomeModel;

/// Both kernels on one problem, one and two threads; every sum compared.
void ExpectKernelsAgree(Problem pb, const SensorModel& m, double ref_nT) {
  for (int threads : {1, 2}) {
    pb.num_threads = threads;
    for (bool jacobian : {true, false}) {
      pb.kernel = KernelChoice::kPortable;
      const NormalEquations a = Accumulate(pb, m, ref_nT, jacobian);
      pb.kernel = KernelChoice::kAvx2;
      const NormalEquations b = Accumulate(pb, m, ref_nT, jacobian);
      SCOPED_TRACE(testing::Message() << threads << " threads, jacobian " << jacobian);
      EXPECT_EQ(a.count, b.count);
      EXPECT_EQ(a.finite, b.finite);
      EXPECT_NEAR(a.cost, b.cost, kTolerance * a.cost);
      EXPECT_NEAR(a.sum_weight, b.sum_weight, kTolerance * a.sum_weight);
      EXPECT_NEAR(a.sum_weighted_r2, b.sum_weighted_r2, kTolerance * a.sum_weighted_r2);
      if (!jacobian) continue;
      const Eigen::Index p = a.jtj.rows();
      ASSERT_EQ(b.jtj.rows(), p);
      ASSERT_EQ(b.jtr.size(), p);
      // Σ ρ'·r², the "diagonal" of the residual column √ρ'·r, scales JᵀWr.
      const double rr = a.sum_weighted_r2;
      for (Eigen::Index i = 0; i < p; ++i) {
        for (Eigen::Index j = 0; j < p; ++j) {
          const double scale = std::sqrt(a.jtj(i, i) * a.jtj(j, j));
          ASSERT_GT(scale, 0.0);
          EXPECT_NEAR(a.jtj(i, j), b.jtj(i, j), kTolerance * scale) << i << "," << j;
        }
        EXPECT_NEAR(a.jtr[i], b.jtr[i], kTolerance * std::sqrt(a.jtj(i, i) * rr)) << i;
      }
    }
  }
}

TEST(Avx2Kernel, AllParametersGivenReference) {
  if (!Avx2KernelSupported()) GTEST_SKIP() << "this CPU does not run AVX2 + FMA code";
  for (const Eigen::Index n : {Eigen::Index{1}, Eigen::Index{131}, Eigen::Index{20001}}) {
    const Dataset d = RandomData(n, 4);  // sizes not multiples of 4 or of the block
    const DatasetView view(d);
    Problem pb;
    pb.data = &view;
    for (int j = 0; j < NumParameters(4); ++j) pb.free.push_back(j);
    SCOPED_TRACE(n);
    ExpectKernelsAgree(pb, SomeModel(4), 0.0);
  }
}

TEST(Avx2Kernel, SubsetRobustLossesUnknownReferenceSelectionNoChannels) {
  if (!Avx2KernelSupported()) GTEST_SKIP() << "this CPU does not run AVX2 + FMA code";
  const Dataset d = RandomData(20003, 2);
  const DatasetView view(d);
  Problem pb;
  pb.data = &view;
  pb.free = {1, 2, 3, 4, 5, 6, 7, 8, 10, 14, NumParameters(2)};  // a fixed, R free
  pb.unknown_reference = true;
  pb.selection.block_length = 1000;
  pb.selection.parity = 1;
  for (LossFunction loss : {LossFunction::kSquared, LossFunction::kHuber, LossFunction::kCauchy}) {
    pb.loss = loss;
    pb.loss_scale_nT = 5000.0;
    SCOPED_TRACE(static_cast<int>(loss));
    ExpectKernelsAgree(pb, SomeModel(2), 30000.0);
  }
  const Dataset d0 = RandomData(5000, 0);  // K = 0, bias only
  const DatasetView view0(d0);
  pb.data = &view0;
  pb.free = {6, 7, 8};
  pb.unknown_reference = false;
  pb.selection = {};
  pb.loss = LossFunction::kSquared;
  ExpectKernelsAgree(pb, SomeModel(0), 0.0);
}

TEST(Avx2Kernel, StridedViewOfRowMajorArrays) {
  if (!Avx2KernelSupported()) GTEST_SKIP() << "this CPU does not run AVX2 + FMA code";
  // Samples as rows of one table (x, y, z, u0, u1, u2, ref): the strides a column store has.
  const Dataset d = RandomData(3001, 3);
  Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor> table(d.size(), 7);
  table.leftCols(3) = d.raw_nT.transpose();
  table.middleCols(3, 3) = d.aux.transpose();
  table.col(6) = d.ref_nT;
  using Strides = DatasetView::Strides;
  const DatasetView view(
      DatasetView::FieldMap(table.data(), 3, d.size(), Strides(7, 1)),
      DatasetView::ChannelMap(table.data() + 3, 3, d.size(), Strides(7, 1)), d.aux_names,
      DatasetView::SeriesMap(table.data() + 6, d.size(), Eigen::InnerStride<>(7)),
      DatasetView::SeriesMap(nullptr, 0, Eigen::InnerStride<>(1)), "table");
  Problem pb;
  pb.data = &view;
  for (int j = 0; j < NumParameters(3); ++j) pb.free.push_back(j);
  ExpectKernelsAgree(pb, SomeModel(3), 0.0);
}

TEST(Avx2Kernel, ModelTermsAndUnavailableKernelRefuse) {
  const Dataset d = RandomData(100, 1);
  const DatasetView view(d);
  Problem pb;
  pb.data = &view;
  pb.free = {6, 7, 8};
  pb.terms.temperature_channel = 0;
  pb.kernel = KernelChoice::kAvx2;
  EXPECT_THROW(Accumulate(pb, SomeModel(1), 0.0, true), std::logic_error);
}

/// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) { setenv(name, value, 1); }
  ~ScopedEnv() { unsetenv(name_); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
};

TEST(Avx2Kernel, EnvironmentForcesThePortableKernelAndTheFitIsTheSame) {
  if (!Avx2KernelSupported()) GTEST_SKIP() << "this CPU does not run AVX2 + FMA code";
  ASSERT_EQ(std::getenv("MAGCAL_DISABLE_AVX2"), nullptr);
  EXPECT_TRUE(Avx2KernelSelected());
  sim::PassConfig cfg;
  cfg.duration_s = 6000.0;
  const Dataset data = sim::SimulatePass(cfg).data;
  FitOptions o;
  o.level = ModelLevel::kFull;
  const FitResult fast = Calibrate(data, o);
  FitResult portable;
  {
    const ScopedEnv env("MAGCAL_DISABLE_AVX2", "1");
    EXPECT_FALSE(Avx2KernelSelected());
    portable = Calibrate(data, o);
  }
  {
    const ScopedEnv env("MAGCAL_DISABLE_AVX2", "0");  // "0" does not disable
    EXPECT_TRUE(Avx2KernelSelected());
  }
  ASSERT_TRUE(fast.summary.IsUsable());
  ASSERT_TRUE(portable.summary.IsUsable());
  const Eigen::VectorXd xf = fast.model.Pack(), xp = portable.model.Pack();
  ASSERT_EQ(xf.size(), xp.size());
  for (Eigen::Index j = 0; j < xf.size(); ++j) {
    if (!fast.estimated[static_cast<std::size_t>(j)]) continue;
    // Rounding moves the optimum by far less than its uncertainty.
    EXPECT_LT(std::abs(xf[j] - xp[j]), 1e-4 * fast.sigma[j]) << fast.parameter_names[j];
    EXPECT_NEAR(fast.sigma[j], portable.sigma[j], 1e-6 * fast.sigma[j]);
  }
  EXPECT_NEAR(fast.rmse_after_nT, portable.rmse_after_nT, 1e-9 * fast.rmse_after_nT);
}

}  // namespace
}  // namespace magcal
