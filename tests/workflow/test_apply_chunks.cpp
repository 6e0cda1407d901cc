// The chunked, multi-threaded `apply` against the row-by-row path (threads = 1, the reader's
// Next): with read blocks of a few kB and chunks of a few rows, so that a simulated pass spans
// hundreds of blocks and thousands of chunks, the output bytes, the summary and the first error
// (its file, line and column) must be the same, for a constant model, time bins, a bias drift,
// a temperature scale and channels interpolated from a telemetry file.
#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/io/csv_reader.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/apply/apply.h"
#include "magcal/workflow/file/calibration_bins.h"
#include "magcal/workflow/file/calibration_file.h"
#include "magcal/workflow/simulate/simulated_csv.h"

namespace magcal::workflow {
namespace {

using magcal::testing::ReadAll;
using magcal::testing::TempDir;

constexpr double kStart = 1291247400.0;     // 2010-12-01T23:50:00Z: the pass crosses midnight
const Eigen::Vector3d kDrift(20, -20, 10);  // nT/day

sim::SimulatedPass Pass() {
  sim::PassConfig c;
  c.seed = 11;
  c.start_unix_s = kStart;
  c.duration_s = 1500;
  c.bias_drift_nT_per_day = kDrift;
  return sim::SimulatePass(c);
}

// The simulated CSV with what the reader must handle around the chunk cuts: comment and blank
// lines, CRLF line ends, quoted fields (one with "" inside) in a column apply does not read.
std::string MessyCsv(const sim::SimulatedPass& pass, const TempDir& dir) {
  {
    io::AtomicOutputFile out(dir.File("plain.csv"));
    WriteSimulatedCsv(pass, out);
    out.Commit();
  }
  std::istringstream in(ReadAll(dir.File("plain.csv")));
  std::string line, text;
  std::getline(in, line);
  text = "# simulated pass\n" + line + "\n";
  for (int i = 0; std::getline(in, line); ++i) {
    if (i % 97 == 13) text += "# a comment, \"quoted\"\n";
    if (i % 131 == 7) text += "  \r\n";
    if (i % 3 == 1)
      line = "\"" + line.substr(0, line.find(',')) + "\"" + line.substr(line.find(','));
    if (i % 29 == 5) line = "\"x\"\"y\"" + line.substr(line.find(','));  // the ISO time column
    text += line + (i % 5 == 0 ? "\r\n" : "\n");
  }
  return text;
}

struct Outcome {
  std::string text;   // the output file ("" if none)
  std::string error;  // what() of the InputError, "" if none
  ApplySummary summary;
};

Outcome Apply(const CalibrationFile& cal, const std::string& input, ApplyOptions o, int threads,
              const TempDir& dir) {
  o.threads = threads;
  o.chunk_bytes = 1500;  // a few rows
  io::CsvOptions csv;
  csv.buffer_bytes = 4096;  // a few blocks... of ten rows
  const std::string out_path = dir.File("out.csv");
  Outcome r;
  try {
    io::CsvReader in(input, csv);
    io::AtomicOutputFile out(out_path);
    r.summary = ApplyCalibration(cal, in, out, o);
    out.Commit();
    r.text = ReadAll(out_path);
    std::remove(out_path.c_str());
  } catch (const InputError& e) {
    r.error = e.what();
  }
  return r;
}

// Row by row and chunked on 2 and 3 threads: the same bytes, summary and error.
void ExpectSameEverywhere(const CalibrationFile& cal, const std::string& input,
                          const ApplyOptions& o, const TempDir& dir, Outcome* serial = nullptr) {
  const Outcome want = Apply(cal, input, o, 1, dir);
  for (const int threads : {2, 3}) {
    const Outcome got = Apply(cal, input, o, threads, dir);
    EXPECT_EQ(got.error, want.error) << threads;
    EXPECT_TRUE(got.text == want.text) << threads << " threads: the output differs";
    EXPECT_EQ(got.summary.rows_in, want.summary.rows_in);
    EXPECT_EQ(got.summary.rows_out, want.summary.rows_out);
    EXPECT_EQ(got.summary.rows_dropped, want.summary.rows_dropped);
    EXPECT_EQ(got.summary.warnings, want.summary.warnings);
  }
  if (serial) *serial = want;
}

class ApplyChunks : public ::testing::Test {
 protected:
  void SetUp() override {
    pass_ = Pass();
    input_ = dir_.Write("in.csv", MessyCsv(pass_, dir_));
    truth_ = MakeTruthFile(pass_.truth, pass_.data.aux_names, {});
    truth_.meta.time_column = "unix_s";
  }
  TempDir dir_;
  sim::SimulatedPass pass_;
  std::string input_;
  CalibrationFile truth_;
};

TEST_F(ApplyChunks, ConstantModelGivesTheRowByRowBytes) {
  Outcome serial;
  ExpectSameEverywhere(truth_, input_, {}, dir_, &serial);
  ASSERT_EQ(serial.error, "");
  EXPECT_EQ(serial.summary.rows_out, static_cast<std::size_t>(pass_.data.size()));
  // Every row kept in order, with its line end normalised and four columns appended.
  std::istringstream out(serial.text);
  std::string line;
  std::getline(out, line);
  EXPECT_NE(line.find(",bx_cal_nT,by_cal_nT,bz_cal_nT,b_cal_nT"), std::string::npos);
  std::size_t rows = 0;
  while (std::getline(out, line)) {
    ASSERT_EQ(line.find('\r'), std::string::npos) << rows;
    ++rows;
  }
  EXPECT_EQ(rows, static_cast<std::size_t>(pass_.data.size()));
}

TEST_F(ApplyChunks, TimeBinsDriftAndTemperatureGiveTheRowByRowBytes) {
  CalibrationFile bins = truth_;
  bins.bins = DriftTruthBins(pass_.truth, kDrift, kStart, pass_.data.time_s);
  ASSERT_EQ(bins.bins->bins.size(), 2u);  // two UTC days
  ExpectSameEverywhere(bins, input_, {}, dir_);

  CalibrationFile drift = truth_;
  drift.levels[0].has_bias_drift = true;
  drift.levels[0].bias_drift_nT_per_day = kDrift;
  drift.levels[0].bias_drift_reference_time_s = kStart;
  ExpectSameEverywhere(drift, input_, {}, dir_);

  CalibrationFile temperature = truth_;
  temperature.levels[0].temperature_scale_per_degC = Eigen::Vector3d(1e-3, -2e-3, 5e-4);
  temperature.levels[0].temperature_channel = pass_.data.aux_names[0];
  temperature.levels[0].temperature_reference_degC = 0.2;
  ExpectSameEverywhere(temperature, input_, {}, dir_);
}

TEST_F(ApplyChunks, TelemetryInterpolationGivesTheRowByRowBytesAndCounts) {
  // The field without channels, the current from a telemetry file every 3 s with a 60 s gap,
  // starting late and ending early: rows outside its span and in the gap are dropped.
  SensorModel m = SensorModel::Identity(1);
  m.bias_nT = Eigen::Vector3d(100, -200, 300);
  m.s_nT_per_unit.col(0) = Eigen::Vector3d(1000, 0, -500);
  const CalibrationFile cal = MakeTruthFile(m, {"i_bat"}, {"A"});
  std::string field = "t,bx,by,bz\n", tel = "time,i_bat\n";
  for (int t = 0; t < 3000; ++t) {
    field += std::to_string(t) + "," + std::to_string(30000 + t) + ",20000,-10000\n";
  }
  for (int t = 100; t < 2900; t += 3) {
    if (t > 1000 && t < 1060) continue;
    tel += std::to_string(t) + "," + std::to_string(2.0 + 1e-4 * t) + "\n";
  }
  ApplyOptions o;
  o.telemetry_file = dir_.Write("tel.csv", tel);
  Outcome serial;
  ExpectSameEverywhere(cal, dir_.Write("f.csv", field), o, dir_, &serial);
  ASSERT_EQ(serial.error, "");
  EXPECT_EQ(serial.summary.rows_dropped, 200u + 59u) << serial.summary.warnings[0];
}

// A bad cell, a short row and a row outside the bins in later blocks: the same message naming
// the file, its line and column, and no output left.
TEST_F(ApplyChunks, AnErrorInALaterBlockNamesItsLineAndLeavesNoOutput) {
  const std::string text = ReadAll(input_);
  // The first data row at or after line 1201: its line number and where it starts.
  std::size_t at = 0, line = 1;
  for (; line < 1201 || text[at] == '#' || text[at] == ' '; ++line) at = text.find('\n', at) + 1;
  const std::string where = ":" + std::to_string(line) + ": ";
  const std::size_t comma = text.find(',', text.find(',', at) + 1);  // before bx_nT
  const std::string bad_cell = dir_.Write(
      "bad_cell.csv", text.substr(0, comma + 1) + "12x4" + text.substr(text.find(',', comma + 1)));
  const std::string short_row =
      dir_.Write("short.csv", text.substr(0, at) + "1,2,3\n" + text.substr(at));
  const int entries = dir_.Count();
  Outcome serial;
  ExpectSameEverywhere(truth_, bad_cell, {}, dir_, &serial);
  EXPECT_NE(serial.error.find("bad_cell.csv" + where + "column bx_nT (column 3): malformed number"),
            std::string::npos)
      << serial.error;
  ExpectSameEverywhere(truth_, short_row, {}, dir_, &serial);
  EXPECT_NE(serial.error.find("short.csv" + where + "row has 3 fields"), std::string::npos)
      << serial.error;
  CalibrationFile first_day = truth_;
  first_day.bins = DriftTruthBins(pass_.truth, kDrift, kStart, pass_.data.time_s);
  first_day.bins->bins.pop_back();  // rows after midnight are in no bin
  ExpectSameEverywhere(first_day, input_, {}, dir_, &serial);
  EXPECT_NE(serial.error.find("is in no bin"), std::string::npos) << serial.error;
  EXPECT_EQ(dir_.Count(), entries);  // no output file, no temporary
}

// The unit check on the first 1000 rows comes in file order with the rows' own errors.
TEST_F(ApplyChunks, TheUnitCheckAndRowErrorsComeInFileOrder) {
  std::string gauss = "bx,by,bz\n";
  for (int i = 0; i < 3000; ++i) gauss += i == 2500 ? "0.3,x,0.2\n" : "0.3,0.1,0.2\n";
  const CalibrationFile cal = MakeTruthFile(SensorModel::Identity(0), {}, {});
  Outcome serial;
  ExpectSameEverywhere(cal, dir_.Write("g.csv", gauss), {}, dir_, &serial);
  EXPECT_NE(serial.error.find("almost certainly gauss"), std::string::npos) << serial.error;
  gauss.replace(gauss.find("0.3,0.1", 9 + 400 * 12), 7, "0.3,yyy");  // a bad row before row 1000
  ExpectSameEverywhere(cal, dir_.Write("g2.csv", gauss), {}, dir_, &serial);
  EXPECT_NE(serial.error.find("g2.csv:402: column by (column 2)"), std::string::npos)
      << serial.error;
}

}  // namespace
}  // namespace magcal::workflow
