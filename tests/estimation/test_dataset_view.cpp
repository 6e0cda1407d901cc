// DatasetView: the estimation reads arrays held elsewhere, in any strided layout, exactly as it
// reads its own Dataset.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "magcal/core/dataset.h"
#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/sim/simulator.h"

namespace magcal {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The data set's arrays in foreign layouts: raw and channels row-major ((3, N) and (K, N) in
/// numpy's C order: one axis contiguous), the reference every second value of a longer array.
struct ForeignArrays {
  RowMajor raw, aux;
  Eigen::VectorXd ref_interleaved, time;
  explicit ForeignArrays(const Dataset& d)
      : raw(d.raw_nT),
        aux(d.aux),
        ref_interleaved(Eigen::VectorXd::Zero(2 * d.size())),
        time(d.time_s) {
    for (Eigen::Index i = 0; i < d.size(); ++i) ref_interleaved[2 * i] = d.ref_nT[i];
  }
  DatasetView View(const Dataset& d) const {
    using S = DatasetView::Strides;
    const Eigen::Index n = d.size();
    return DatasetView(DatasetView::FieldMap(raw.data(), 3, n, S(1, n)),
                       DatasetView::ChannelMap(aux.data(), aux.rows(), n, S(1, n)), d.aux_names,
                       DatasetView::SeriesMap(ref_interleaved.data(), n, Eigen::InnerStride<>(2)),
                       DatasetView::SeriesMap(time.data(), time.size(), Eigen::InnerStride<>(1)),
                       "foreign");
  }
};

class DatasetViewFit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    sim::PassConfig cfg;
    cfg.duration_s = 3000.0;
    pass_ = new sim::SimulatedPass(sim::SimulatePass(cfg));
  }
  static void TearDownTestSuite() { delete pass_; }
  static sim::SimulatedPass* pass_;
};
sim::SimulatedPass* DatasetViewFit::pass_ = nullptr;

void ExpectIdentical(const FitResult& a, const FitResult& b) {
  ASSERT_EQ(a.summary.status, b.summary.status);
  const Eigen::VectorXd pa = a.model.Pack(), pb = b.model.Pack();
  for (Eigen::Index j = 0; j < pa.size(); ++j) {
    EXPECT_EQ(pa[j], pb[j]) << a.parameter_names[static_cast<std::size_t>(j)];
    EXPECT_EQ(a.sigma[j], b.sigma[j]) << a.parameter_names[static_cast<std::size_t>(j)];
  }
  EXPECT_EQ(a.rmse_after_nT, b.rmse_after_nT);
  EXPECT_EQ(a.outliers, b.outliers);
  EXPECT_EQ(a.temperature_scale_per_degC, b.temperature_scale_per_degC);
  EXPECT_EQ(a.diagnostics.size(), b.diagnostics.size());
}

TEST_F(DatasetViewFit, StridedLayoutsFitExactlyAsTheOwningDataset) {
  const Dataset& d = pass_->data;
  const ForeignArrays foreign(d);
  const DatasetView view = foreign.View(d);
  ASSERT_NE(view.raw_nT.innerStride(), 1);  // really another layout
  FitOptions plain;
  ExpectIdentical(Calibrate(view, plain), Calibrate(d, plain));
  FitOptions staged;  // the extended path: a prior with the bias held, and a Huber loss
  staged.prior = SensorModel::Identity(d.num_channels());
  staged.prior->bias_nT = Eigen::Vector3d(100.0, -50.0, 20.0);
  staged.hold = ParseParameterGroups("bias");
  staged.loss = LossFunction::kHuber;
  ExpectIdentical(Calibrate(view, staged), Calibrate(d, staged));
  const std::vector<FitResult> a = CompareModelLevels(view, plain),
                               b = CompareModelLevels(d, plain);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t l = 0; l < a.size(); ++l) {
    ExpectIdentical(a[l], b[l]);
    EXPECT_EQ(a[l].holdout_rmse_nT, b[l].holdout_rmse_nT);
  }
}

TEST_F(DatasetViewFit, ValidationNamesTheSampleWhateverTheStrides) {
  const Dataset& d = pass_->data;
  ForeignArrays foreign(d);
  foreign.raw(1, 41) = std::numeric_limits<double>::quiet_NaN();  // sample 42, field y
  try {
    Calibrate(foreign.View(d));
    FAIL() << "a NaN was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sample 42: value is not finite"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("field y"), std::string::npos) << e.what();
  }
}

TEST_F(DatasetViewFit, ToDatasetCopiesTheViewedSamples) {
  const Dataset& d = pass_->data;
  const ForeignArrays foreign(d);
  const Dataset copy = foreign.View(d).ToDataset();
  EXPECT_EQ(copy.raw_nT, d.raw_nT);
  EXPECT_EQ(copy.aux, d.aux);
  EXPECT_EQ(copy.ref_nT, d.ref_nT);
  EXPECT_EQ(copy.aux_names, d.aux_names);
  EXPECT_EQ(copy.source, "foreign");
}

}  // namespace
}  // namespace magcal
