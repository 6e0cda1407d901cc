// Bins of sample times and of a column: calendar bounds and labels against dates worked out by
// hand (2010-12-01 was a Wednesday of ISO week 48).
#include <gtest/gtest.h>

#include <string>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/estimation/bins.h"

namespace magcal {
namespace {

TEST(Bins, CalendarDaysWeeksAndMonths) {
  const double t0 = ParseIso8601Utc("2010-12-01T12:00:00Z");
  Eigen::VectorXd t(4);
  t << t0, t0 + 86400.0, t0 + 6 * 86400.0, t0 + 31 * 86400.0;  // Dec 1, Dec 2, Dec 7, Jan 1
  const BinAssignment days = AssignTimeBins(t, BinSpec::Parse("day"));
  ASSERT_EQ(days.num_bins(), 4);
  EXPECT_EQ(days.bins[0].label, "2010-12-01");
  EXPECT_EQ(days.bins[0].begin_s, ParseIso8601Utc("2010-12-01"));
  EXPECT_EQ(days.bins[0].end_s, ParseIso8601Utc("2010-12-02"));
  EXPECT_EQ(days.bins[3].label, "2011-01-01");

  const BinAssignment weeks = AssignTimeBins(t, BinSpec::Parse("week"));
  ASSERT_EQ(weeks.num_bins(), 3);  // W48 (Mon Nov 29 – Sun Dec 5), W49, 2010-W52 (Jan 1 2011)
  EXPECT_EQ(weeks.bins[0].label, "2010-W48");
  EXPECT_EQ(weeks.bins[0].begin_s, ParseIso8601Utc("2010-11-29"));
  EXPECT_EQ(weeks.bins[1].label, "2010-W49");
  EXPECT_EQ(weeks.bins[2].label, "2010-W52");
  EXPECT_EQ(weeks.bin_of, (std::vector<int>{0, 0, 1, 2}));

  const BinAssignment months = AssignTimeBins(t, BinSpec::Parse("month"));
  ASSERT_EQ(months.num_bins(), 2);
  EXPECT_EQ(months.bins[0].label, "2010-12");
  EXPECT_EQ(months.bins[0].end_s, ParseIso8601Utc("2011-01-01"));
  EXPECT_EQ(months.bins[0].num_samples, 3);
  EXPECT_EQ(FindTimeBin(months, ParseIso8601Utc("2010-12-31T23:59:59Z")), 0);
  EXPECT_EQ(FindTimeBin(months, ParseIso8601Utc("2011-02-01")), -1);

  const BinAssignment two = AssignTimeBins(t, BinSpec::Parse("2"));
  EXPECT_EQ(two.spec.width_days, 2.0);
  EXPECT_EQ(two.bin_of[0], two.bin_of[1]);  // day 14944 and 14945 share a 2-day block
}

TEST(Bins, ColumnValuesAndRefusals) {
  Eigen::VectorXd pass(5), t(5);
  pass << 3, 1, 3, 1, 7;
  t << 10, 11, 12, 13, 14;
  const BinSpec spec = BinSpec::Parse("pass_id");
  EXPECT_EQ(spec.kind, BinKind::kColumn);
  const BinAssignment b = AssignColumnBins(pass, t, spec);
  ASSERT_EQ(b.num_bins(), 3);
  EXPECT_EQ(b.bins[0].label, "pass_id=1");
  EXPECT_EQ(b.bins[0].begin_s, 11.0);
  EXPECT_GT(b.bins[0].end_s, 13.0);
  EXPECT_EQ(b.bin_of, (std::vector<int>{1, 0, 1, 0, 2}));
  pass[2] = std::nan("");
  EXPECT_THROW(AssignColumnBins(pass, t, spec), InputError);
  EXPECT_THROW(AssignTimeBins(t, BinSpec::Parse("-1")), InputError);
  EXPECT_THROW(AssignTimeBins(t, spec), InputError);
}

// Degenerate widths and bin counts are refused before any memory is spent on the bins: --bins
// 1e-300 and 1e308 put every sample in one bin labelled 1970-01-01, and 10^5 bins took 0.9 GB.
TEST(Bins, DegenerateWidthsAndTooManyBinsAreRefused) {
  for (const char* w : {"1e-300", "1e308", "1e-6"}) {
    std::string why;
    EXPECT_FALSE(BinSpec::Parse(w).IsValid(&why)) << w;
    EXPECT_NE(why.find("1 s .. 100 years"), std::string::npos) << why;
  }
  EXPECT_TRUE(BinSpec::Parse("0.5").IsValid());
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(kMaxBins + 1, 0.0, kMaxBins * 86400.0);
  try {
    AssignTimeBins(t, BinSpec::Parse("day"));
    ADD_FAILURE() << "accepted " << kMaxBins + 1 << " bins";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("exceed the limit of"), std::string::npos) << e.what();
  }
  EXPECT_EQ(AssignTimeBins(t.head(kMaxBins), BinSpec::Parse("day")).num_bins(), kMaxBins);
  const Eigen::VectorXd ids = Eigen::VectorXd::LinSpaced(kMaxBins + 1, 1.0, kMaxBins + 1.0);
  EXPECT_THROW(AssignColumnBins(ids, t, BinSpec::Parse("pass_id")), InputError);
}

}  // namespace
}  // namespace magcal
