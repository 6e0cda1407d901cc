// `magcal log` end to end on the real PX4 logs in tests/io/data/logs: the summary, --csv as a
// Unix filter and with -o, and the refusals (exit codes, messages, no file left behind).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/run_cli.h"
#include "magcal/io/csv_reader.h"

namespace {

using magcal::testing::RunCli;
namespace fs = std::filesystem;

std::string Log(const std::string& file) { return std::string(MAGCAL_LOG_DATA_DIR) + "/" + file; }

TEST(CliLog, SummaryListsInstancesCountsAndMagParameters) {
  const auto r = RunCli("log '" + Log("sample_log_small.ulg") + "'");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("PX4 ULog"), std::string::npos) << r.out;
  // sensor_mag instances 0 and 1 with 6 messages each (the independent reading in the README).
  std::istringstream lines(r.out);
  std::string line;
  int mags = 0;
  while (std::getline(lines, line)) {
    std::istringstream w(line);
    std::string topic;
    int inst = -1;
    std::size_t n = 0;
    w >> topic >> inst >> n;
    if (topic == "sensor_mag") {
      EXPECT_EQ(n, 6u) << line;
      EXPECT_EQ(inst, mags);
      ++mags;
    }
    if (topic == "vehicle_magnetometer") {
      EXPECT_EQ(n, 319u) << line;
    }
  }
  EXPECT_EQ(mags, 2);
  EXPECT_NE(r.out.find("CAL_MAG0_XOFF = "), std::string::npos);
  EXPECT_EQ(r.out.find("BAT1_N_CELLS"), std::string::npos);  // not a magnetometer parameter
  EXPECT_NE(RunCli("log --all-params '" + Log("sample_log_small.ulg") + "'").out.find("BAT"),
            std::string::npos);
}

TEST(CliLog, CsvOfOneInstanceToStdoutAndFile) {
  const auto r = RunCli("log '" + Log("sample_log_small.ulg") + "' --csv sensor_mag --instance 1");
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream in(r.out);
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_EQ(header.rfind("time_us,time_s,timestamp_sample,device_id,x,y,z,", 0), 0u) << header;
  // First sensor_mag 1 sample (the independent reading of the file).
  EXPECT_EQ(first.rfind("21310848,21.310848,21309716,592905,0.42620489", 0), 0u) << first;
  int rows = 0;
  for (std::string l; std::getline(in, l);) ++rows;
  EXPECT_EQ(rows, 5);

  const fs::path dir = fs::path(::testing::TempDir()) / "magcal_cli_log";
  fs::create_directories(dir);
  const std::string out = (dir / "mag.csv").string();
  ASSERT_EQ(
      RunCli("log '" + Log("sample_log_small.ulg") + "' --csv sensor_mag -o '" + out + "'").status,
      0);
  magcal::io::CsvReader csv(out);
  int n = 0;
  while (csv.Next()) ++n;
  EXPECT_EQ(n, 6);
  fs::remove_all(dir);
}

TEST(CliLog, RefusalsNameTheProblem) {
  auto r = RunCli("log '" + Log("sample_log_small.ulg") + "' --csv sensor_mag --instance 3", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("no instance 3; it has 0 1"), std::string::npos) << r.out;
  r = RunCli("log '" + Log("sample_log_small.ulg") + "' --csv no_such_topic", true);
  EXPECT_EQ(r.status, 1);
  r = RunCli("log '" + Log("README.md") + "'", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("not a flight log"), std::string::npos) << r.out;
  r = RunCli("log '" + Log("sample_log_small.ulg") + "' -o x.csv", true);
  EXPECT_EQ(r.status, 2);
  // A corrupt copy: refused with the byte offset, and no half-written -o file.
  const fs::path dir = fs::path(::testing::TempDir()) / "magcal_cli_log_bad";
  fs::create_directories(dir);
  std::ifstream src(Log("sample_log_small.ulg"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(src)), std::istreambuf_iterator<char>());
  std::size_t pos = 16;  // walk the messages to the middle one and break its type byte
  while (pos < bytes.size() / 2) {
    pos += 3 + (static_cast<unsigned char>(bytes[pos]) |
                (static_cast<unsigned char>(bytes[pos + 1]) << 8));
  }
  bytes[pos + 2] = '\x07';
  const std::string bad = (dir / "flight").string();  // no extension: detected by content
  std::ofstream(bad, std::ios::binary) << bytes;
  const std::string out = (dir / "out.csv").string();
  r = RunCli("log '" + bad + "' --csv sensor_mag -o '" + out + "'", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("flight: byte " + std::to_string(pos) + ": not a ULog message"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

TEST(CliLog, CsvCommandsNameALogInsteadOfParsingIt) {
  // `field` reads CSV only: a log is named as such, with what to do (not "row has 1 field").
  const auto r = RunCli("field '" + Log("sample.ulg") + "'", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("sample.ulg: this is a PX4 ULog flight log, not CSV: `magcal log FILE`"),
            std::string::npos)
      << r.out;
}

}  // namespace

// ---- calibrate, report and export on logs (the simulated recordings, known truth) ----

#include "common/log_writers.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/reference.h"
#include "magcal/workflow/file/calibration_json.h"

namespace {

using magcal::testing::LogTruth;

double IgrfField(const LogTruth& t) {
  const auto m = magcal::field::MagneticModel::BuiltinOrFile("igrf");
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  Eigen::VectorXd ts(1), lat(1), lon(1), h(1);
  ts << t.utc0_unix_s + 20.0;
  lat << t.lat_deg * kDeg;
  lon << t.lon_deg * kDeg;
  h << t.alt_km;
  return magcal::field::FieldMagnitudeAlongGeodetic(m, ts, lat, lon, h)[0];
}

class CliLogJobs : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("magcal_cli_log_jobs_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const magcal::testing::Bytes& b) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    return p;
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(CliLogJobs, Px4LogCalibrateReportExport) {
  const LogTruth truth;
  const std::string log =
      Write("flight", magcal::testing::SimulatedPx4Log(truth, IgrfField(truth)));
  const std::string cal = Path("cal.json");
  auto r = RunCli("calibrate '" + log +
                      "' --ref-model igrf --aux battery_current --level full -o '" + cal + "'",
                  true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("magnetometer: sensor_mag[0]"), std::string::npos) << r.out;
  const auto file = magcal::workflow::ReadCalibrationJson(cal);
  const auto& p = file.Selected().model;
  EXPECT_NEAR((p.bias_nT - truth.bias_nT).cwiseAbs().maxCoeff(), 0.0, 5.0) << p.bias_nT;
  EXPECT_NEAR((p.s_nT_per_unit.col(0) - truth.s_nT_per_A).cwiseAbs().maxCoeff(), 0.0, 2.0);
  r = RunCli("report '" + cal + "' '" + log + "' --ref-model igrf --aux battery_current -o '" +
                 Path("report") + "'",
             true);
  EXPECT_EQ(r.status, 0) << r.out;
  r = RunCli("export '" + cal + "' --format px4 --comp-channel battery_current -o '" +
                 Path("px4.params") + "'",
             true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("in use per " + log), std::string::npos) << r.out;
  // CAL_MAG0_XOFF: 0.1 G in use per the log; the exported one is the fitted bias (0.12 G).
  EXPECT_NE(r.out.find("CAL_MAG0_XOFF"), std::string::npos) << r.out;
  std::istringstream lines(r.out);
  for (std::string l; std::getline(lines, l);) {
    std::istringstream w(l);
    std::string name;
    double in_use = 0, exported = 0;
    if (w >> name >> in_use >> exported && name == "CAL_MAG0_XOFF") {
      EXPECT_NEAR(in_use, 0.1, 1e-6);
      EXPECT_NEAR(exported, truth.bias_nT.x() / 1e5, 1e-4);
    }
  }
}

TEST_F(CliLogJobs, ArduPilotLogCalibrateAndExportBesideCompassOffsets) {
  const LogTruth truth;
  const std::string log =
      Write("00000042.BIN", magcal::testing::SimulatedArduPilotLog(truth, IgrfField(truth)));
  const std::string cal = Path("cal.json");
  auto r = RunCli("calibrate '" + log + "' --ref-model igrf --aux battery_current -o '" + cal + "'",
                  true);
  ASSERT_EQ(r.status, 0) << r.out;
  const magcal::workflow::CalibrationFile file = magcal::workflow::ReadCalibrationJson(cal);
  const auto& p = file.Selected().model;
  EXPECT_NEAR((p.bias_nT - truth.bias_nT).cwiseAbs().maxCoeff(), 0.0, 40.0) << p.bias_nT;
  r = RunCli("export '" + cal + "' --format ardupilot", true);
  ASSERT_EQ(r.status, 0) << r.out;
  std::istringstream lines(r.out);
  bool seen = false;
  for (std::string l; std::getline(lines, l);) {
    std::istringstream w(l);
    std::string name;
    double in_use = 0, exported = 0;
    if (w >> name >> in_use >> exported && name == "COMPASS_OFS_X") {
      seen = true;
      EXPECT_EQ(in_use, -120.0);  // the offsets the simulated vehicle used: -bias
      EXPECT_NEAR(exported, -120.0, 0.5);
    }
  }
  EXPECT_TRUE(seen) << r.out;
}

}  // namespace
