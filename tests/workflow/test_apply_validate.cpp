#include <gtest/gtest.h>

#include <cmath>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/apply/apply.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_file.h"
#include "magcal/workflow/simulate/simulated_csv.h"
#include "magcal/workflow/validate/cross_validation.h"

namespace magcal::workflow {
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
    io::AtomicOutputFile out(p);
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
    io::AtomicOutputFile out(in_path);
    WriteSimulatedCsv(pass, out);
    out.Commit();
  }
  const CalibrationFile truth = MakeTruthFile(pass.truth, pass.data.aux_names, {});
  const std::string out_path = dir.File("cal.csv");
  io::CsvReader in(in_path);
  io::AtomicOutputFile out(out_path);
  const ApplySummary s = ApplyCalibration(truth, in, out);
  out.Commit();
  EXPECT_EQ(s.rows_in, static_cast<std::size_t>(pass.data.size()));
  EXPECT_EQ(s.rows_out, s.rows_in);
  io::CsvReader r(out_path);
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
  io::CsvReader in(p);
  io::AtomicOutputFile out(dir.File("o.csv"));
  EXPECT_THROW(ApplyCalibration(truth, in, out), InputError);
  const std::string e = dir.Write("e.csv", "bx,by,bz,i_px\n");
  io::CsvReader in2(e);
  io::AtomicOutputFile out2(dir.File("o2.csv"));
  EXPECT_THROW(ApplyCalibration(truth, in2, out2), InputError);
}

TEST(Apply, ChannelsFromATelemetryFileAreInterpolatedNeverExtrapolated) {
  testing::TempDir dir;
  SensorModel m = SensorModel::Identity(1);
  m.bias_nT = Eigen::Vector3d(100, -200, 300);
  m.s_nT_per_unit.col(0) = Eigen::Vector3d(1000, 0, -500);  // nT per A
  const CalibrationFile cal = MakeTruthFile(m, {"i_bat"}, {"A"});
  // Field at t = 0..10 s; the current (2 A + 0.1 A/s · t) logged every 2 s from t = 2 to 8.
  std::string field = "t,bx,by,bz\n";
  for (int t = 0; t <= 10; ++t) field += std::to_string(t) + ",30000,20000,10000\n";
  const std::string data = dir.Write("f.csv", field);
  const std::string tel = dir.Write("tel.csv", "time,i_bat\n2,2.2\n4,2.4\n6,2.6\n8,2.8\n");
  ApplyOptions o;
  o.telemetry_file = tel;
  const std::string out_path = dir.File("o.csv");
  io::CsvReader in(data);
  io::AtomicOutputFile out(out_path);
  const ApplySummary s = ApplyCalibration(cal, in, out, o);
  out.Commit();
  EXPECT_EQ(s.rows_in, 11u);
  EXPECT_EQ(s.rows_out, 7u);  // t = 2..8
  EXPECT_EQ(s.rows_dropped, 4u);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_NE(s.warnings[0].find("4 outside"), std::string::npos) << s.warnings[0];
  io::CsvReader r(out_path);
  const int cx = r.RequireColumn("bx_cal_nT"), cz = r.RequireColumn("bz_cal_nT");
  while (r.Next()) {
    const double t = r.Number(0), u = 2.0 + 0.1 * t;
    EXPECT_NEAR(r.Number(cx), 30000 - 100 - 1000 * u, 2e-3) << t;
    EXPECT_NEAR(r.Number(cz), 10000 - 300 + 500 * u, 2e-3) << t;
  }
}

TEST(Apply, ImplausibleUnitsAreRefusedAndTheOutputAbandoned) {
  testing::TempDir dir;
  const CalibrationFile cal = MakeTruthFile(SensorModel::Identity(0), {}, {});  // recorded in nT
  const std::string p = dir.Write("g.csv", "bx,by,bz\n0.3,0.1,0.2\n0.1,0.3,-0.2\n-0.2,0.1,0.3\n");
  const std::string out_path = dir.File("o.csv");
  try {
    io::CsvReader in(p);
    io::AtomicOutputFile out(out_path);
    ApplyCalibration(cal, in, out);
    out.Commit();
    FAIL() << "accepted gauss data as nT";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("almost certainly gauss"), std::string::npos) << e.what();
  }
  EXPECT_EQ(dir.Count(), 1);  // only the input
  ApplyOptions o;
  o.units = "G";
  io::CsvReader in(p);
  io::AtomicOutputFile out(out_path);
  EXPECT_EQ(ApplyCalibration(cal, in, out, o).rows_out, 3u);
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
}  // namespace magcal::workflow
