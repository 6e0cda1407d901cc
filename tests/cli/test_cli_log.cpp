// `magcal log` end to end on the real PX4 logs in tests/io/data/logs: the summary, --csv as a
// Unix filter and with -o, and the refusals (exit codes, messages, no file left behind).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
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

namespace {

// Output that never arrived is a failure: `magcal log FILE > /dev/full` exited 0.
TEST(CliLog, AFullStandardOutputIsAFailure) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const std::string err = (fs::temp_directory_path() / "magcal_full_err.txt").string();
  const std::string cmd = std::string("'") + MAGCAL_CLI_PATH + "' log '" + Log("sample.ulg") +
                          "' > /dev/full 2> '" + err + "'";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 1);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("writing to standard output failed"), std::string::npos) << text;
  fs::remove(err);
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

// An ArduPilot parameter file: NAME -> value.
std::map<std::string, double> ReadParams(const std::string& text) {
  std::map<std::string, double> out;
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) {
    if (l.empty() || l[0] == '#') continue;
    const auto comma = l.find(',');
    if (comma != std::string::npos) out[l.substr(0, comma)] = std::stod(l.substr(comma + 1));
  }
  return out;
}

// ArduPilot's correction (AP_Compass_Backend::correct_field, milligauss), re-implemented from its
// published equation: field = M·(s·(raw + OFS)) + MOT·current, M from DIA/ODI (identity when
// unset), s = COMPASS_SCALE (applied within 0.8..1.3, as ArduPilot does).
Eigen::Vector3d CorrectField(const std::map<std::string, double>& p, const std::string& n,
                             const Eigen::Vector3d& raw_mG, double current_A) {
  const auto get = [&](const std::string& k, double fallback) {
    const auto it = p.find(k);
    return it == p.end() ? fallback : it->second;
  };
  const Eigen::Vector3d ofs(get("COMPASS_OFS" + n + "_X", 0), get("COMPASS_OFS" + n + "_Y", 0),
                            get("COMPASS_OFS" + n + "_Z", 0));
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d dia(get("COMPASS_DIA" + n + "_X", 0), get("COMPASS_DIA" + n + "_Y", 0),
                            get("COMPASS_DIA" + n + "_Z", 0));
  if (!dia.isZero()) {
    const double ox = get("COMPASS_ODI" + n + "_X", 0), oy = get("COMPASS_ODI" + n + "_Y", 0),
                 oz = get("COMPASS_ODI" + n + "_Z", 0);
    m << dia.x(), ox, oy, ox, dia.y(), oz, oy, oz, dia.z();
  }
  double scale = get("COMPASS_SCALE" + n, 0);
  if (!(scale > 0.8 && scale < 1.3)) scale = 1.0;
  const Eigen::Vector3d mot(get("COMPASS_MOT" + n + "_X", 0), get("COMPASS_MOT" + n + "_Y", 0),
                            get("COMPASS_MOT" + n + "_Z", 0));
  const double motct = get("COMPASS_MOTCT", 0);
  const Eigen::Vector3d motor =
      motct == 2 ? Eigen::Vector3d(mot * current_A) : Eigen::Vector3d::Zero();
  return m * (scale * (raw_mG + ofs)) + motor;
}

// The largest angle (deg) between the truth field and compass `n`'s raw readings corrected by
// the parameters `p`, over the recording.
double WorstHeadingErrorDeg(const LogTruth& truth, double field_nT, int instance,
                            const std::map<std::string, double>& p, const std::string& n) {
  double worst = 0.0;
  for (int i = 0; i < truth.samples; ++i) {
    const double amps = LogTruth::CurrentA(LogTruth::BootS(i));
    const Eigen::Vector3d b_true =
        truth.RawNT(i, field_nT) - truth.bias_nT - truth.s_nT_per_A * amps;
    const Eigen::Vector3d raw =
        b_true + magcal::testing::InstanceBiasNT(truth, instance) + truth.s_nT_per_A * amps;
    const Eigen::Vector3d c = CorrectField(p, n, raw / 100.0, amps);
    const double cosang = c.normalized().dot(b_true.normalized());
    worst = std::max(worst, std::acos(std::min(1.0, cosang)) * 180.0 / 3.14159265358979323846);
  }
  return worst;
}

TEST_F(CliLogJobs, ArduPilotInstanceTwoExportsItsOwnSlotWithItsCurrent) {
  const LogTruth truth;
  const double field = IgrfField(truth);
  const std::string log =
      Write("three.BIN", magcal::testing::SimulatedArduPilotLog(truth, field, {0, 1, 2}));
  const std::string cal = Path("cal2.json");
  auto r = RunCli("calibrate '" + log +
                      "' --log-instance 2 --ref-model igrf --aux "
                      "battery_current -o '" +
                      cal + "'",
                  true);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto file = magcal::workflow::ReadCalibrationJson(cal);
  EXPECT_EQ(file.meta.log_instance, 2);
  EXPECT_EQ(file.meta.log_topic, "MAG");
  EXPECT_NEAR((file.Selected().model.bias_nT - magcal::testing::InstanceBiasNT(truth, 2))
                  .cwiseAbs()
                  .maxCoeff(),
              0.0, 60.0);
  // The export writes compass 3's slot (COMPASS_OFS3_*) with the current compensation carried
  // (the calibration's only channel), and the file alone reproduces the field through
  // ArduPilot's own equation.
  const std::string out = Path("cal2.param");
  r = RunCli("export '" + cal + "' --format ardupilot -o '" + out + "'", true);
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto p = ReadParams(text);
  ASSERT_TRUE(p.count("COMPASS_OFS3_X")) << text;
  EXPECT_FALSE(p.count("COMPASS_OFS_X")) << text;
  EXPECT_EQ(p.at("COMPASS_MOTCT"), 2.0) << text;
  EXPECT_EQ(p.at("COMPASS_SCALE3"), 1.0) << text;  // a scale left in use would rescale it
  EXPECT_LT(WorstHeadingErrorDeg(truth, field, 2, p, "3"), 1.0);
  // The same parameters in compass 1's slot, as before, would be off by degrees.
  EXPECT_GT(WorstHeadingErrorDeg(truth, field, 0, p, "3"), 5.0);
  // An --instance that is not the calibration's sensor is refused, naming the right one.
  r = RunCli("export '" + cal + "' --format ardupilot --instance 0", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--instance 2"), std::string::npos) << r.out;
  // validate re-reads instance 2 (not compass 1, whose RMSE would be thousands of nT).
  r = RunCli("validate '" + cal + "' '" + log + "'", true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("magnetometer: MAG[2]"), std::string::npos) << r.out;
  std::istringstream rows(r.out);
  double after = -1;
  for (std::string l; std::getline(rows, l);) {
    std::istringstream w(l);
    std::string set;
    double n = 0, before = 0;
    if (l.rfind(log, 0) == 0 && w >> set >> n >> before >> after) break;
  }
  EXPECT_GT(after, 0.0) << r.out;
  EXPECT_LT(after, 100.0) << r.out;  // at the calibration's noise, not thousands of nT
}

TEST_F(CliLogJobs, AsLoggedIsRecordedWarnedAndNotExportedAsAbsolute) {
  const LogTruth truth;
  const std::string log =
      Write("aslogged.BIN", magcal::testing::SimulatedArduPilotLog(truth, IgrfField(truth)));
  const std::string cal = Path("aslogged.json");
  auto r = RunCli("calibrate '" + log +
                      "' --log-as-logged --ref-model igrf --aux "
                      "battery_current -o '" +
                      cal + "'",
                  true);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("warning: MAG kept as logged"), std::string::npos) << r.out;
  EXPECT_TRUE(magcal::workflow::ReadCalibrationJson(cal).meta.log_as_logged);
  r = RunCli("export '" + cal + "' --format ardupilot -o '" + Path("x.param") + "'", true);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("--log-as-logged"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(Path("x.param")));
}

}  // namespace
