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

// Every kind of bad value, in every array, anywhere in a data set long enough for the
// whole-array check to run in vector steps, is found and named with its sample.
TEST(Dataset, EveryNonFiniteValueIsFoundWhereverItIs) {
  const double bad[] = {std::nan(""), INFINITY, -INFINITY};
  for (const Eigen::Index at : {Eigen::Index{0}, Eigen::Index{517}, Eigen::Index{999}}) {
    for (const double v : bad) {
      for (int array = 0; array < 4; ++array) {
        Dataset d;
        d.source = "long.csv";
        d.raw_nT = Eigen::Matrix3Xd::Random(3, 1000) * 1e30;  // large, still finite
        d.aux = Eigen::MatrixXd::Random(2, 1000);
        d.aux_names = {"i_a", "i_b"};
        d.time_s = Eigen::VectorXd::LinSpaced(1000, 0.0, 999.0);
        d.ref_nT = Eigen::VectorXd::Constant(1000, 45000);
        ASSERT_NO_THROW(d.Validate());
        if (array == 0) d.raw_nT(2, at) = v;
        if (array == 1) d.aux(1, at) = v;
        if (array == 2) d.time_s[at] = v;
        if (array == 3) d.ref_nT[at] = v;
        try {
          d.Validate();
          ADD_FAILURE() << "array " << array << " sample " << at << " value " << v;
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("sample " + std::to_string(at + 1) + ":"),
                    std::string::npos)
              << e.what();
        }
      }
    }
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
