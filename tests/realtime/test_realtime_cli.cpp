// magcal export and magcal track end to end, and the cross-check of DESIGN §4: the corrected
// stream of `magcal apply` equals the Corrector's output to the last printed digit (and the
// Corrector equals the exported C header's function bit for bit: check_c_header.c).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "magcal/io/csv_reader.h"
#include "magcal/io/csv_writer.h"
#include "magcal/realtime/corrector.h"
#include "magcal/realtime/export.h"
#include "magcal/workflow/calibration_json.h"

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
  /// Runs `magcal ARGS` in the temporary directory; returns the exit code.
  int Run(const std::string& args) {
    const std::string cmd = "cd '" + dir_.string() + "' && '" MAGCAL_CLI_PATH "' " + args +
                            " < /dev/null > stdout.txt 2> stderr.txt";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  std::string Err() const { return ReadAll(dir_ / "stderr.txt"); }
  fs::path dir_;
};

TEST_F(RealtimeCli, ApplyEqualsTheCorrectorToTheLastPrintedDigit) {
  ASSERT_EQ(Run("simulate --duration 600 -o pass.csv"), 0) << Err();
  ASSERT_EQ(Run("apply pass.truth.json pass.csv -o applied.csv --decimals 6"), 0) << Err();
  const workflow::CalibrationFile cal = workflow::ReadCalibrationJson(P("pass.truth.json"));
  const FitResult& level = cal.Selected();
  const Corrector corrector(level.model, cal.meta.channel_names);
  io::CsvReader in(P("applied.csv"));
  const int bx = in.RequireColumn("bx_nT"), by = in.RequireColumn("by_nT"),
            bz = in.RequireColumn("bz_nT");
  const int cx = in.RequireColumn("bx_cal_nT"), cy = in.RequireColumn("by_cal_nT"),
            cz = in.RequireColumn("bz_cal_nT");
  std::vector<int> ch;
  for (const auto& name : cal.meta.channel_names) ch.push_back(in.RequireColumn(name));
  ASSERT_EQ(ch.size(), 4u);
  int rows = 0, mismatches = 0;
  while (in.Next()) {
    const double raw[3] = {in.Number(bx), in.Number(by), in.Number(bz)};
    double u[4];
    for (int k = 0; k < 4; ++k) u[k] = in.Number(ch[static_cast<std::size_t>(k)]);
    double out[3];
    corrector.Correct(raw, u, out);
    const int cols[3] = {cx, cy, cz};
    for (int axis = 0; axis < 3; ++axis) {
      std::string mine;
      io::AppendNumber(&mine, out[axis], 6);
      if (mine != in.field(cols[axis])) {
        if (++mismatches <= 5) {
          ADD_FAILURE() << "line " << in.line() << " axis " << axis << ": apply "
                        << in.field(cols[axis]) << ", Corrector " << mine;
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
  for (const char* format : {"json", "c-header", "px4", "ardupilot"}) {
    ASSERT_EQ(Run(std::string("export pass.truth.json --format ") + format + " -o out.txt"), 0)
        << Err();
    EXPECT_EQ(ReadAll(dir_ / "out.txt"), ExportCalibration(level.model, cal.meta.channel_names,
                                                           ParseExportFormat(format), options))
        << format;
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
