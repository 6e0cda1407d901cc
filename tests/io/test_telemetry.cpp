#include <gtest/gtest.h>

#include <cmath>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/telemetry.h"

namespace magcal::io {
namespace {

TimeSeries Linear(const std::vector<double>& t) {
  // Two channels, u0 = 2t + 1 and u1 = -t: linear interpolation reproduces them exactly.
  TimeSeries s;
  s.time_s = t;
  s.names = {"u0", "u1"};
  s.values.resize(2, static_cast<Eigen::Index>(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    s.values(0, static_cast<Eigen::Index>(i)) = 2 * t[i] + 1;
    s.values(1, static_cast<Eigen::Index>(i)) = -t[i];
  }
  return s;
}

TEST(Telemetry, InterpolatesLinearChannelsExactlyInAnyOrder) {
  const TimeSeries s = Linear({0, 1, 2, 3, 4, 5});
  Eigen::VectorXd t(5);
  t << 4.75, 0.5, 2.0, 0.0, 5.0;
  const MergeResult r = Interpolate(s, t);
  for (Eigen::Index j = 0; j < t.size(); ++j) {
    ASSERT_TRUE(r.valid[static_cast<std::size_t>(j)]) << j;
    EXPECT_NEAR(r.values(0, j), 2 * t[j] + 1, 1e-12);
    EXPECT_NEAR(r.values(1, j), -t[j], 1e-12);
  }
  EXPECT_EQ(r.outside_span, 0u);
  EXPECT_EQ(r.in_gap, 0u);
  EXPECT_DOUBLE_EQ(r.max_gap_used_s, 3.0);  // 3 × median spacing of 1 s
}

TEST(Telemetry, NeverExtrapolatesAndFlagsGaps) {
  // Spacing 1 s, then a 10 s gap between 3 and 13.
  const TimeSeries s = Linear({0, 1, 2, 3, 13, 14, 15});
  Eigen::VectorXd t(6);
  t << -0.1, 15.1, 8.0, 3.0, 13.5, 2.5;
  const MergeResult r = Interpolate(s, t);
  EXPECT_FALSE(r.valid[0]);  // before the span
  EXPECT_FALSE(r.valid[1]);  // after the span
  EXPECT_FALSE(r.valid[2]);  // inside the gap
  EXPECT_TRUE(r.valid[3]);   // on the sample at the gap's start
  EXPECT_TRUE(r.valid[4]);
  EXPECT_TRUE(r.valid[5]);
  EXPECT_EQ(r.outside_span, 2u);
  EXPECT_EQ(r.in_gap, 1u);
  EXPECT_EQ(r.num_gaps, 1u);
  EXPECT_TRUE(std::isnan(r.values(0, 2)));
  EXPECT_NEAR(r.values(0, 4), 2 * 13.5 + 1, 1e-12);

  MergeOptions wide;
  wide.max_gap_s = 20.0;  // the user accepts the gap
  const MergeResult w = Interpolate(s, t, wide);
  EXPECT_TRUE(w.valid[2]);
  EXPECT_NEAR(w.values(1, 2), -8.0, 1e-12);
  EXPECT_FALSE(w.valid[0]);  // still never extrapolated
}

TEST(Telemetry, StreamingLookupMatchesBatch) {
  const TimeSeries s = Linear({0, 0.5, 1.5, 2, 4, 4.1, 6});
  MergeOptions o;
  o.max_gap_s = 2.5;
  std::size_t hint = 0;
  Eigen::VectorXd v(2);
  for (double t = -1; t <= 7; t += 0.05) {
    Eigen::VectorXd one(1);
    one << t;
    const MergeResult b = Interpolate(s, one, o);
    const bool ok = InterpolateAt(s, t, 2.5, &hint, v);
    ASSERT_EQ(ok, b.valid[0]) << t;
    if (ok) {
      EXPECT_NEAR(v[0], b.values(0, 0), 1e-12);
    }
  }
}

TEST(Telemetry, ReadsFileAndRefusesNonIncreasingTimes) {
  testing::TempDir dir;
  const std::string good = dir.Write("tel.csv",
                                     "time,i_px\n2010-12-01T00:00:00Z,0.1\n"
                                     "2010-12-01T00:00:10Z,0.3\n");
  const TimeSeries s = ReadTimeSeries(good, {"i_px"});
  ASSERT_EQ(s.time_s.size(), 2u);
  EXPECT_EQ(s.time_s[1] - s.time_s[0], 10.0);
  EXPECT_EQ(s.values(0, 1), 0.3);
  // Two different rows at one time: refused naming both lines.
  const std::string bad = dir.Write("bad.csv", "t,i\n0,1\n1,2\n1,3\n");
  try {
    ReadTimeSeries(bad, {"i"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(":4:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("lines 3 and 4"), std::string::npos) << e.what();
  }
  // Out of order and duplicated (a logger that wrote a packet twice): sorted and dropped.
  const std::string messy = dir.Write("messy.csv", "t,i\n0,1\n2,3\n1,2\n2,3\n");
  const TimeSeries m = ReadTimeSeries(messy, {"i"});
  ASSERT_EQ(m.time_s, (std::vector<double>{0, 1, 2}));
  EXPECT_EQ(m.values(0, 1), 2.0);
  ASSERT_EQ(m.warnings.size(), 2u);
  EXPECT_NE(m.warnings[0].find("duplicate row (lines 5)"), std::string::npos) << m.warnings[0];
  EXPECT_NE(m.warnings[1].find("sorted"), std::string::npos) << m.warnings[1];
  // Boot milliseconds (time_boot_ms, as MAVLink logs them) with the UTC of boot.
  const std::string ms = dir.Write("ms.csv", "time_boot_ms,i\n1500,1\n2500,2\nx,3\n");
  TimeSeriesOptions o;
  o.time_offset = "2025-01-01T00:00:00Z";
  EXPECT_THROW(ReadTimeSeries(ms, {"i"}, o), InputError);  // "x" is not a time
  o.skip_bad_rows = true;
  const TimeSeries b = ReadTimeSeries(ms, {"i"}, o);
  ASSERT_EQ(b.time_s.size(), 2u);
  EXPECT_DOUBLE_EQ(b.time_s[0], 1735689601.5);
  EXPECT_EQ(b.time_column, "time_boot_ms");
  EXPECT_NE(b.warnings[0].find("lines 4"), std::string::npos) << b.warnings[0];
  const std::string one = dir.Write("one.csv", "t,i\n0,1\n");
  EXPECT_THROW(ReadTimeSeries(one, {"i"}), InputError);
}

}  // namespace
}  // namespace magcal::io
