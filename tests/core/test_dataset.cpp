#include <gtest/gtest.h>

#include <cmath>

#include "magcal/core/dataset.h"
#include "magcal/core/error.h"

namespace magcal {
namespace {

Dataset Small() {
  Dataset d;
  d.source = "small.csv";
  d.raw_nT = Eigen::Matrix3Xd::Random(3, 5) * 40000;
  d.aux = Eigen::MatrixXd::Random(1, 5);
  d.aux_names = {"i_bat"};
  d.ref_nT = Eigen::VectorXd::Constant(5, 45000);
  return d;
}

TEST(Dataset, ValidAndSlice) {
  const Dataset d = Small();
  EXPECT_NO_THROW(d.Validate());
  const Dataset s = d.Slice(1, 3);
  EXPECT_EQ(s.size(), 3);
  EXPECT_EQ(s.raw_nT.col(0), d.raw_nT.col(1));
  EXPECT_EQ(s.aux(0, 2), d.aux(0, 3));
}

TEST(Dataset, NonFiniteNamesSampleAndColumn) {
  Dataset d = Small();
  d.aux(0, 3) = std::nan("");
  try {
    d.Validate();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "small.csv");
    EXPECT_EQ(e.column(), "i_bat");
    EXPECT_NE(std::string(e.what()).find("sample 4"), std::string::npos);
  }
}

TEST(Dataset, MismatchedSizesAndBadReference) {
  Dataset d = Small();
  d.ref_nT.resize(4);
  EXPECT_THROW(d.Validate(), InputError);
  d = Small();
  d.ref_nT[0] = -1;
  EXPECT_THROW(d.Validate(), InputError);
  d = Small();
  d.aux_names.clear();
  EXPECT_THROW(d.Validate(), InputError);
}

}  // namespace
}  // namespace magcal
