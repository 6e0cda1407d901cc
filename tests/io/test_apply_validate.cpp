#include <gtest/gtest.h>

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/io/apply.h"
#include "magcal/io/calibration_json.h"
#include "magcal/io/cross_validation.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/dataset_reader.h"
#include "magcal/io/simulated_csv.h"
#include "magcal/sim/simulator.h"
#include "test_util.h"

namespace magcal::io {
namespace {

sim::SimulatedPass ShortPass(std::uint64_t seed, double noise_nT, double quant_nT) {
  sim::PassConfig c;
  c.seed = seed;
  c.duration_s = 600;
  c.noise_nT = noise_nT;
  c.quantization_nT = quant_nT;
  return sim::SimulatePass(c);
}

TEST(SimulatedCsv, ReadsBackExactly) {
  const sim::SimulatedPass pass = ShortPass(5, 60, 128);
  testing::TempDir dir;
  const std::string p = dir.File("pass.csv");
  {
    AtomicOutputFile out(p);
    WriteSimulatedCsv(pass, out);
    out.Commit();
  }
  DatasetOptions o;
  o.aux_columns = pass.data.aux_names;
  o.reference = ReferenceSource::kColumn;
  o.ref_column = "bref_nT";
  const LoadedDataset d = LoadDataset(p, o);
  EXPECT_EQ(d.data.raw_nT, pass.data.raw_nT);  // shortest round-trip numbers
  EXPECT_EQ(d.data.aux, pass.data.aux);
  EXPECT_EQ(d.data.ref_nT, pass.data.ref_nT);
  EXPECT_EQ(d.data.time_s, pass.data.time_s);
  EXPECT_EQ(d.meta.field_columns, (std::vector<std::string>{"bx_nT", "by_nT", "bz_nT"}));
}

TEST(Apply, TruthModelRecoversTheTrueFieldToTheNoise) {
  // Noise-free, unquantised data: applying the truth gives the true sensor-frame field exactly
  // (to the output's 1e-3 nT rounding and double arithmetic).
  const sim::SimulatedPass pass = ShortPass(2, 0, 0);
  testing::TempDir dir;
  const std::string in_path = dir.File("pass.csv");
  {
    AtomicOutputFile out(in_path);
    WriteSimulatedCsv(pass, out);
    out.Commit();
  }
  const CalibrationFile truth = MakeTruthFile(pass.truth, pass.data.aux_names, {});
  const std::string out_path = dir.File("cal.csv");
  CsvReader in(in_path);
  AtomicOutputFile out(out_path);
  const ApplySummary s = ApplyCalibration(truth, in, out);
  out.Commit();
  EXPECT_EQ(s.rows_in, static_cast<std::size_t>(pass.data.size()));
  EXPECT_EQ(s.rows_out, s.rows_in);
  CsvReader r(out_path);
  ASSERT_EQ(r.num_columns(), 4 + SimulatedCsvColumns(pass.data.aux_names).size());
  const int cx = r.RequireColumn("bx_cal_nT"), tx = r.RequireColumn("bx_true_nT");
  const int cb = r.RequireColumn("b_cal_nT"), rb = r.RequireColumn("bref_nT");
  Eigen::Index i = 0;
  while (r.Next()) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.Number(cx + k), r.Number(tx + k), 2e-3) << i;
    EXPECT_NEAR(r.Number(cb), r.Number(rb), 2e-3);
    ++i;
  }
  EXPECT_EQ(i, pass.data.size());
}

TEST(Apply, MissingChannelAndNoRows) {
  testing::TempDir dir;
  const CalibrationFile truth = MakeTruthFile(SensorModel::Identity(1), {"i_px"}, {});
  const std::string p = dir.Write("a.csv", "bx,by,bz\n1,2,3\n");
  CsvReader in(p);
  AtomicOutputFile out(dir.File("o.csv"));
  EXPECT_THROW(ApplyCalibration(truth, in, out), InputError);
  const std::string e = dir.Write("e.csv", "bx,by,bz,i_px\n");
  CsvReader in2(e);
  AtomicOutputFile out2(dir.File("o2.csv"));
  EXPECT_THROW(ApplyCalibration(truth, in2, out2), InputError);
}

TEST(CrossValidation, TruthHasNoResidualOnNoiseFreeData) {
  const sim::SimulatedPass a = ShortPass(1, 0, 0), b = ShortPass(2, 0, 0);
  CalibrationFile f = MakeTruthFile(a.truth, a.data.aux_names, {});
  FitResult identity = f.levels[0];
  identity.level = ModelLevel::kBias;
  identity.model = SensorModel::Identity(a.data.num_channels());
  f.levels.insert(f.levels.begin(), identity);
  f.selected = 1;
  const CrossValidationTable t = CrossValidate(f, {a.data, b.data});
  ASSERT_EQ(t.rows.size(), 2u);
  for (const auto& r : t.rows) {
    EXPECT_GT(r.rmse_before_nT, 1000.0);  // a bias of a few µT is far above the noise
    EXPECT_DOUBLE_EQ(r.rmse_after_nT[0], r.rmse_before_nT);  // identity changes nothing
    EXPECT_LT(r.rmse_after_nT[1], 1e-6);
  }
  EXPECT_NE(t.Format().find("full*"), std::string::npos);
  EXPECT_NE(t.FormatCsv().find("rmse_after_full_nT"), std::string::npos);
}

}  // namespace
}  // namespace magcal::io
