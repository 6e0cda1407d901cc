#include <gtest/gtest.h>

#include <cmath>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/workflow/dataset/dataset_reader.h"

namespace magcal::workflow {
namespace {

using testing::TempDir;

std::string What(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(LoadDataset, MicroteslaFromSuffixAuxAndReferenceColumn) {
  TempDir dir;
  const std::string p = dir.Write("d.csv",
                                  "unix_s,bx_uT,by_uT,bz_uT,i_px,bref_nT\n"
                                  "100,30,-20,10,0.25,40000\n"
                                  "101,31.5,-19,12,0.5,40100\n");
  DatasetOptions o;
  o.aux_columns = {"i_px"};
  o.reference = ReferenceSource::kColumn;
  o.ref_column = "bref_nT";
  const LoadedDataset d = LoadDataset(p, o);
  ASSERT_EQ(d.data.size(), 2);
  EXPECT_EQ(d.data.raw_nT(0, 0), 30000.0);
  EXPECT_EQ(d.data.raw_nT(0, 1), 31500.0);
  EXPECT_EQ(d.data.raw_nT(1, 1), -19000.0);
  EXPECT_EQ(d.data.aux(0, 1), 0.5);
  EXPECT_EQ(d.data.ref_nT[1], 40100.0);  // the reference's own suffix (nT) wins
  EXPECT_EQ(d.data.time_s[1], 101.0);
  EXPECT_EQ(d.meta.field_unit, io::FieldUnit::kMicrotesla);
  EXPECT_EQ(d.meta.field_scale_to_nT, 1000.0);
  EXPECT_EQ(d.meta.reference_source, ReferenceSource::kColumn);
  EXPECT_EQ(d.meta.input_sha256.size(), 64u);
  EXPECT_EQ(d.lines.ToVector(), (std::vector<std::size_t>{2, 3}));
}

TEST(LoadDataset, ContradictoryAndImplausibleUnits) {
  TempDir dir;
  const std::string p = dir.Write("d.csv", "bx_uT,by_uT,bz_uT\n30,-20,10\n");
  DatasetOptions o;
  o.units = "nT";
  EXPECT_NE(What([&] { LoadDataset(p, o); }).find("contradictory units"), std::string::npos);
  const std::string g = dir.Write("g.csv", "bx,by,bz\n0.3,-0.2,0.25\n0.31,-0.2,0.25\n");
  DatasetOptions n;
  n.units = "nT";
  EXPECT_NE(What([&] { LoadDataset(g, n); }).find("almost certainly gauss"), std::string::npos);
  n.units = "G";
  const LoadedDataset d = LoadDataset(g, n);
  EXPECT_EQ(d.data.raw_nT(0, 0), 30000.0);
  DatasetOptions c;
  c.units = "counts";
  EXPECT_FALSE(c.IsValid());  // needs --counts-scale
  c.counts_scale_nT = 100000.0;
  EXPECT_EQ(LoadDataset(g, c).data.raw_nT(2, 1), 25000.0);
}

TEST(LoadDataset, HeaderWithoutRowsAndMissingColumns) {
  TempDir dir;
  const std::string h = dir.Write("h.csv", "bx,by,bz\n# only a comment\n");
  EXPECT_NE(What([&] { LoadDataset(h, {}); }).find("no data rows"), std::string::npos);
  const std::string m = dir.Write("m.csv", "bx,by\n1,2\n");
  EXPECT_NE(What([&] { LoadDataset(m, {}); }).find("missing field columns"), std::string::npos);
  const std::string a = dir.Write("a.csv", "bx,by,bz\n30000,1,1\n");
  DatasetOptions o;
  o.aux_columns = {"i_px"};
  const std::string w = What([&] { LoadDataset(a, o); });
  EXPECT_NE(w.find("missing column 'i_px'"), std::string::npos) << w;
}

TEST(LoadDataset, UnneededTimeColumnThatCannotBeReadIsIgnored) {
  TempDir dir;
  const std::string p =
      dir.Write("d.csv", "date,bx,by,bz\n12/01/2010,30000,1,1\n12/02/2010,1,30000,1\n");
  const LoadedDataset d = LoadDataset(p, {});
  EXPECT_EQ(d.data.size(), 2);
  EXPECT_EQ(d.data.time_s.size(), 0);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("date (column 1)"), std::string::npos) << d.warnings[0];
  DatasetOptions o;
  o.time_column = "date";  // asked for: an error
  EXPECT_NE(What([&] { LoadDataset(p, o); }).find("malformed time '12/01/2010'"),
            std::string::npos);
}

TEST(LoadDataset, ConstantReference) {
  TempDir dir;
  const std::string p = dir.Write("c.csv", "bx,by,bz\n30000,1,1\n1,30000,1\n");
  DatasetOptions o;
  o.reference = ReferenceSource::kConstant;
  o.ref_constant_nT = 48500;
  const LoadedDataset d = LoadDataset(p, o);
  ASSERT_EQ(d.data.ref_nT.size(), 2);
  EXPECT_EQ(d.data.ref_nT[1], 48500.0);
  EXPECT_EQ(d.meta.reference_constant_nT, 48500.0);
}

TEST(LoadDataset, ReferenceInTheWrongUnitIsRefused) {
  // An unsuffixed reference column is read in the field's unit (nT here): µT numbers would be
  // a 40 nT reference, fitted into scale factors of ~1000. Refused, naming the column and the
  // unit the numbers are in; a suffix (bref_uT) or --no-unit-check accepts them.
  TempDir dir;
  const std::string p = dir.Write("r.csv", "bx,by,bz,bref\n30000,1,1,40.0\n1,30000,1,40.1\n");
  DatasetOptions o;
  o.reference = ReferenceSource::kColumn;
  o.ref_column = "bref";
  const std::string w = What([&] { LoadDataset(p, o); });
  EXPECT_NE(w.find("reference column 'bref'"), std::string::npos) << w;
  EXPECT_NE(w.find("almost certainly microtesla"), std::string::npos) << w;
  EXPECT_NE(w.find("bref_uT"), std::string::npos) << w;
  const std::string u = dir.Write("u.csv", "bx,by,bz,bref_uT\n30000,1,1,40.0\n1,30000,1,40.1\n");
  o.ref_column = "bref_uT";
  EXPECT_EQ(LoadDataset(u, o).data.ref_nT[1], 40100.0);
  o.ref_column = "bref";
  o.check_units = false;
  EXPECT_EQ(LoadDataset(p, o).data.ref_nT[0], 40.0);
  // A constant is in nT: 48.5 is a µT value.
  DatasetOptions c;
  c.reference = ReferenceSource::kConstant;
  c.ref_constant_nT = 48.5;
  EXPECT_NE(What([&] { LoadDataset(u, c); }).find("--ref-constant"), std::string::npos);
  c.ref_constant_nT = 48500;
  EXPECT_NO_THROW(LoadDataset(u, c));
}

TEST(LoadDataset, TelemetryMergedByTimeDropsSamplesWithoutIt) {
  TempDir dir;
  // Field at 1 Hz for t = 0..9; telemetry at 0.5 Hz from t = 2 to 8 with a gap from 4 to 8.
  std::string field = "time_s,bx,by,bz\n";
  for (int t = 0; t < 10; ++t) field += std::to_string(t) + ",30000,100,200\n";
  const std::string p = dir.Write("f.csv", field);
  const std::string tel = dir.Write("t.csv", "t,i_px\n2,0.2\n3,0.3\n4,0.4\n8,0.8\n");
  DatasetOptions o;
  o.aux_columns = {"i_px"};
  o.telemetry_file = tel;
  o.max_gap_s = 2.0;
  const LoadedDataset d = LoadDataset(p, o);
  // Kept: t = 2, 3, 4 (inside [2,4]) and 8; dropped: 0, 1, 9 (outside), 5, 6, 7 (gap).
  ASSERT_EQ(d.data.size(), 4);
  EXPECT_EQ(d.data.time_s[3], 8.0);
  EXPECT_NEAR(d.data.aux(0, 1), 0.3, 1e-15);
  EXPECT_NEAR(d.data.aux(0, 3), 0.8, 1e-15);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("dropped 6 samples"), std::string::npos) << d.warnings[0];
  EXPECT_NE(d.warnings[0].find("3 outside"), std::string::npos) << d.warnings[0];
  EXPECT_EQ(d.lines[0], 4u);  // t = 2 is on line 4

  const std::string late = dir.Write("late.csv", "t,i_px\n100,1\n101,2\n");
  o.telemetry_file = late;
  EXPECT_NE(What([&] { LoadDataset(p, o); }).find("no sample remains"), std::string::npos);
}

TEST(LoadDataset, UnitsOfTelemetryColumnsTravelWithTheirValues) {
  // --aux i_px and --ref-column bref name columns that only the telemetry file has, with their
  // units in the names there: the channel is recorded in mA and the reference scaled from µT.
  TempDir dir;
  std::string field = "time_s,bx_nT,by_nT,bz_nT\n";
  for (int t = 0; t < 4; ++t) field += std::to_string(t) + ",30000,100,200\n";
  const std::string p = dir.Write("f.csv", field);
  const std::string tel =
      dir.Write("t.csv", "t,i_px_mA,bref_uT\n0,200,40.5\n1,300,40.6\n2,400,40.7\n3,500,40.8\n");
  DatasetOptions o;
  o.aux_columns = {"i_px"};
  o.telemetry_file = tel;
  o.reference = ReferenceSource::kColumn;
  o.ref_column = "bref";
  const LoadedDataset d = LoadDataset(p, o);
  ASSERT_EQ(d.meta.channel_units, (std::vector<std::string>{"mA"}));
  EXPECT_NEAR(d.data.aux(0, 1), 300.0, 1e-12);
  EXPECT_NEAR(d.data.ref_nT[2], 40700.0, 1e-9);
  // A contradicting --aux-units is refused, naming the telemetry file.
  o.aux_units = {"A"};
  const std::string w = What([&] { LoadDataset(p, o); });
  EXPECT_NE(w.find("t.csv"), std::string::npos) << w;
}

TEST(LoadDataset, ReferenceModelWithoutPositionsIsRefusedClearly) {
  TempDir dir;
  const std::string p = dir.Write("p.csv", "unix_s,bx,by,bz\n1291161600,30000,1,1\n");
  DatasetOptions o;
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  const std::string w = What([&] { LoadDataset(p, o); });
  EXPECT_NE(w.find("position"), std::string::npos) << w;
}

}  // namespace
}  // namespace magcal::workflow
