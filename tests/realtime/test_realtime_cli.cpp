// magcal export and magcal track end to end, and the corrected stream of `magcal apply` against
// the sensor model written out in plain arithmetic (the Corrector equals the exported C header's
// function bit for bit: check_c_header.c).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/run_cli.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/csv_writer.h"
#include "magcal/realtime/corrector.h"
#include "magcal/realtime/export.h"
#include "magcal/workflow/file/calibration_json.h"

namespace magcal {
namespace {

namespace fs = std::filesystem;

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class RealtimeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string templ = (fs::temp_directory_path() / "magcal_rt_cli_XXXXXX").string();
    dir_ = ::mkdtemp(templ.data());
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  /// Runs `magcal ARGS` in the temporary directory; returns the exit code (stderr in Err()).
  int Run(const std::string& args) {
    testing::CliOptions o;
    o.workdir = dir_.string();
    const testing::CliResult r = testing::RunCli(args, o);
    err_ = r.err;
    return r.status;
  }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  std::string Err() const { return err_; }
  fs::path dir_;
  std::string err_;
};

TEST_F(RealtimeCli, ApplyEqualsThePublishedModelInPlainArithmetic) {
  ASSERT_EQ(Run("simulate --duration 600 -o pass.csv"), 0) << Err();
  ASSERT_EQ(Run("apply pass.truth.json pass.csv -o applied.csv --decimals 6"), 0) << Err();
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(P("pass.truth.json"));
  const SensorModel& m = cal.Selected().model;
  // The model of Springmann & Cutler (2012), written out independently of the library:
  // raw = T·B + bias + S·u with T lower-triangular in (a, b, c; rho, phi, lambda), so
  // B = T⁻¹ (raw − bias − S·u) by forward substitution.
  const double t00 = m.a;
  const double t10 = m.b * std::sin(m.rho), t11 = m.b * std::cos(m.rho);
  const double t20 = m.c * std::sin(m.lambda), t21 = m.c * std::sin(m.phi) * std::cos(m.lambda),
               t22 = m.c * std::cos(m.phi) * std::cos(m.lambda);
  io::CsvReader in(P("applied.csv"));
  const int bx = in.RequireColumn("bx_nT"), by = in.RequireColumn("by_nT"),
            bz = in.RequireColumn("bz_nT");
  const int cols[3] = {in.RequireColumn("bx_cal_nT"), in.RequireColumn("by_cal_nT"),
                       in.RequireColumn("bz_cal_nT")};
  std::vector<int> ch;
  for (const auto& name : cal.meta.channel_names) {  // simulated columns: i_px_A for i_px
    ch.push_back(io::FindChannelColumn(in.header(), name));
    ASSERT_GE(ch.back(), 0) << name;
  }
  ASSERT_EQ(ch.size(), 4u);
  ASSERT_EQ(m.num_channels(), 4);
  int rows = 0, mismatches = 0;
  while (in.Next()) {
    double z[3] = {in.Number(bx) - m.bias_nT[0], in.Number(by) - m.bias_nT[1],
                   in.Number(bz) - m.bias_nT[2]};
    for (int k = 0; k < 4; ++k) {
      const double u = in.Number(ch[static_cast<std::size_t>(k)]);
      for (int axis = 0; axis < 3; ++axis) z[axis] -= m.s_nT_per_unit(axis, k) * u;
    }
    double b[3];
    b[0] = z[0] / t00;
    b[1] = (z[1] - t10 * b[0]) / t11;
    b[2] = (z[2] - t20 * b[0] - t21 * b[1]) / t22;
    for (int axis = 0; axis < 3; ++axis) {
      // Printed with 6 decimals: within half a unit of the last digit (and rounding noise).
      const double printed = in.Number(cols[axis]);
      if (std::abs(printed - b[axis]) > 0.5e-6 + 1e-9 * std::abs(b[axis])) {
        if (++mismatches <= 5) {
          ADD_FAILURE() << "line " << in.line() << " axis " << axis << ": apply " << printed
                        << ", T^-1 (raw - bias - S u) " << b[axis];
        }
      }
    }
    ++rows;
  }
  EXPECT_EQ(rows, 600);
  EXPECT_EQ(mismatches, 0);
}

TEST_F(RealtimeCli, ExportWritesWhatTheLibraryWrites) {
  ASSERT_EQ(Run("simulate --duration 300 -o pass.csv"), 0) << Err();
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(P("pass.truth.json"));
  const FitResult& level = cal.Selected();
  ExportOptions options;
  options.source = "pass.truth.json";
  options.channel_units = cal.meta.channel_units;  // the truth records A
  for (const char* format : {"json", "c-header"}) {
    ASSERT_EQ(Run(std::string("export pass.truth.json --format ") + format + " -o out.txt"), 0)
        << Err();
    EXPECT_EQ(ReadAll(dir_ / "out.txt"), ExportCalibration(level.model, cal.meta.channel_names,
                                                           ParseExportFormat(format), options))
        << format;
  }
  // An autopilot carries one compensation channel: with four fitted, one must be chosen (else
  // the others' S would be dropped without a word), and nothing is written.
  for (const char* format : {"px4", "ardupilot"}) {
    std::filesystem::remove(dir_ / "refused.txt");
    EXPECT_EQ(Run(std::string("export pass.truth.json --format ") + format + " -o refused.txt"), 1);
    EXPECT_NE(Err().find("4 channels with a fitted S"), std::string::npos) << Err();
    EXPECT_NE(Err().find("--comp-channel"), std::string::npos) << Err();
    EXPECT_FALSE(std::filesystem::exists(dir_ / "refused.txt"));
  }
  options.compensation_channel = "i_py";
  ASSERT_EQ(Run("export pass.truth.json --format px4 --comp-channel i_py -o out.txt"), 0);
  EXPECT_EQ(ReadAll(dir_ / "out.txt"),
            ExportPx4Params(level.model, cal.meta.channel_names, options));
  // Failures: usage 2, bad data 1, and no output file left behind.
  EXPECT_EQ(Run("export pass.truth.json --format mavlink -o bad.txt"), 2);
  EXPECT_EQ(Run("export missing.json -o bad.txt"), 1);
  EXPECT_EQ(Run("export pass.truth.json --format px4 --comp-channel nope -o bad.txt"), 1);
  EXPECT_NE(Err().find("nope"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "bad.txt"));
}

TEST_F(RealtimeCli, TrackWritesEstimatesAtTheRequestedRate) {
  ASSERT_EQ(Run("simulate --duration 1500 -o pass.csv"), 0) << Err();
  ASSERT_EQ(Run("track pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --noise 70.5 "
                "--warmup 500 --rate 0.01 -o track.csv"),
            0)
      << Err();
  io::CsvReader in(P("track.csv"));
  const int bias_x = in.RequireColumn("bias_x_nT");
  const int sigma_x = in.RequireColumn("sigma_bias_x_nT");
  in.RequireColumn("sigma_s_z_i_ny");
  int rows = 0;
  double last_bias = 0, last_sigma = 0;
  while (in.Next()) {
    last_bias = in.Number(bias_x);
    last_sigma = in.Number(sigma_x);
    ++rows;
  }
  // One row at the end of the warm-up (sample 499), then every 100 s: samples 599, 699, ...,
  // 1499 (the last sample, which is always written).
  EXPECT_EQ(rows, 1 + 10);
  const workflow::CalibrationFile truth = workflow::ReadCalibrationJson(P("pass.truth.json"));
  EXPECT_LT(std::abs(last_bias - truth.Selected().model.bias_nT.x()), 4.0 * last_sigma);
  EXPECT_NE(Err().find("warm-up fit of the first 500 samples"), std::string::npos);
  // With a prior from the truth file (zero covariance: the default prior's variances are used).
  EXPECT_EQ(Run("track pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --prior "
                "pass.truth.json -o track2.csv"),
            0)
      << Err();
  EXPECT_EQ(Run("track pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --rate -1"), 2);
  EXPECT_EQ(Run("track pass.csv --aux i_px --ref-column bref_nT --prior pass.truth.json -o x.csv"),
            1);
  EXPECT_FALSE(fs::exists(dir_ / "x.csv"));
}

}  // namespace
}  // namespace magcal
