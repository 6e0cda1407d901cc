// LoadDataset on flight logs: the simulated recordings of tests/common/log_writers.h (PX4 ULog
// and ArduPilot DataFlash, known truth) and the real PX4 logs of tests/io/data/logs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/log_writers.h"
#include "magcal/core/error.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/field/reference.h"
#include "magcal/io/flight_log.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/dataset/log_dataset.h"

namespace magcal::workflow {
namespace {

namespace fs = std::filesystem;
using testing::LogTruth;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// |B| of IGRF at the truth's place and date: the independent reference.
double IgrfField(const LogTruth& t) {
  const field::MagneticModel m = field::MagneticModel::BuiltinOrFile("igrf");
  Eigen::VectorXd ts(1), lat(1), lon(1), h(1);
  ts << t.utc0_unix_s + 20.0;
  lat << t.lat_deg * kDeg;
  lon << t.lon_deg * kDeg;
  h << t.alt_km;
  return field::FieldMagnitudeAlongGeodetic(m, ts, lat, lon, h)[0];
}

std::string WriteTemp(const std::string& name, const testing::Bytes& b) {
  const std::string path = (fs::path(::testing::TempDir()) / name).string();
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  return path;
}

DatasetOptions ModelOptions() {
  DatasetOptions o;
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  o.aux_columns = {"battery_current"};
  return o;
}

void ExpectTruth(const LoadedDataset& d, const LogTruth& truth, double field_nT, double tol_nT) {
  ASSERT_EQ(d.data.size(), truth.samples);
  for (int i = 0; i < truth.samples; i += 37) {
    const Eigen::Vector3d want = truth.RawNT(i, field_nT);
    EXPECT_NEAR((d.data.raw_nT.col(i) - want).cwiseAbs().maxCoeff(), 0.0, tol_nT) << i;
    EXPECT_NEAR(d.data.aux(0, i), LogTruth::CurrentA(LogTruth::BootS(i)), 0.005) << i;
    EXPECT_NEAR(d.data.time_s[i], truth.utc0_unix_s + LogTruth::BootS(i), 1e-3);
    EXPECT_NEAR(d.data.ref_nT[i], field_nT, 1.0);
  }
  EXPECT_EQ(d.lines[0], 1u);
  ASSERT_FALSE(d.notes.empty());
}

TEST(LogDataset, Px4SensorMagBatteryAndGnssFromTheLogAlone) {
  const LogTruth truth;
  const double f = IgrfField(truth);
  const std::string path = WriteTemp("sim_px4.ulg", testing::SimulatedPx4Log(truth, f));
  const LoadedDataset d = LoadDataset(path, ModelOptions());
  ExpectTruth(d, truth, f, 0.05);  // float gauss
  EXPECT_EQ(d.meta.field_unit, io::FieldUnit::kGauss);
  EXPECT_EQ(d.meta.field_columns[0], "sensor_mag[0].x");
  EXPECT_EQ(d.meta.reference_source, ReferenceSource::kModel);
  EXPECT_NE(d.notes[0].find("sensor_mag[0]"), std::string::npos) << d.notes[0];
}

TEST(LogDataset, ArduPilotMagWithOffsetsUndoneByDefault) {
  const LogTruth truth;
  const double f = IgrfField(truth);
  const std::string path = WriteTemp("sim_ap.bin", testing::SimulatedArduPilotLog(truth, f));
  const LoadedDataset d = LoadDataset(path, ModelOptions());
  ExpectTruth(d, truth, f, 50.1);  // integer milligauss: +/- 0.5 mG
  EXPECT_EQ(d.meta.field_unit, io::FieldUnit::kMilligauss);
  // As logged: the offsets in use (-bias) and the motor offset are still in.
  DatasetOptions o = ModelOptions();
  o.log_as_logged = true;
  const LoadedDataset logged = LoadDataset(path, o);
  const Eigen::Vector3d diff = logged.data.raw_nT.col(0) - d.data.raw_nT.col(0);
  EXPECT_NEAR(diff.x(), -truth.bias_nT.x() + 300.0, 1e-6);
  EXPECT_NEAR(diff.y(), -truth.bias_nT.y() - 200.0, 1e-6);
}

// ArduPilot's old layout (APM 3.x): TimeMS, MAG2 for the second compass, CURR in centiamperes,
// GPS with the GPS time of week in TimeMS and the boot time in T.
TEST(LogDataset, ArduPilotOldLayoutSecondCompassCurrentAndUtc) {
  testing::DataFlashWriter w;
  w.Fmt(129, "PARM", "Nf", "Name,Value");
  w.Fmt(131, "MAG", "Ihhhhhhhhh", "TimeMS,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOfsX,MOfsY,MOfsZ");
  w.Fmt(132, "MAG2", "Ihhhhhhhhh", "TimeMS,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOfsX,MOfsY,MOfsZ");
  w.Fmt(133, "CURR", "IhIhhhf", "TimeMS,ThrOut,ThrInt,Volt,Curr,Vcc,CurrTot");
  w.Fmt(130, "GPS", "BIHBcLLeeEefI",
        "Status,TimeMS,Week,NSats,HDop,Lat,Lng,RelAlt,Alt,Spd,GCrs,VZ,T");
  w.Message(129, {"COMPASS_OFS2_X", 40.0});
  const double week = 1850, tow_ms0 = 200000000;  // 2015-06-22 + 200000 s
  for (double k = 0; k < 50; ++k) {
    const double t_ms = 1000 + 100 * k;
    w.Message(131, {t_ms, 100, 0, 400, 0, 0, 0, 0, 0, 0});
    w.Message(132, {t_ms + 5, 200 + k, -100, 350, 40, -10, 5, 2, 0, -1});
    w.Message(133, {t_ms + 10, 0, 0, 1590, 250 + 10 * k, 5000, 0});
    w.Message(
        130, {3, tow_ms0 + t_ms, week, 9, 120, -337000000, 1512000000, 1500, 4520, 25, 0, 0, t_ms});
  }
  const std::string path = WriteTemp("old_layout.log", w.bytes());
  DatasetOptions o;
  o.reference = ReferenceSource::kUnknownConstant;
  o.log_instance = 1;  // MAG2
  o.aux_columns = {"battery_current"};
  o.check_units = false;
  const LoadedDataset d = LoadDataset(path, o);
  ASSERT_GE(d.data.size(), 40);
  EXPECT_EQ(d.meta.field_columns[0], "MAG2[0].MagX");
  // The first MAG2 sample (1.005 s) precedes the first CURR (1.010 s): dropped, never
  // extrapolated. raw = Mag - MOfs - Ofs (mG): (200 + k - 2 - 40, -100 - 0 + 10, 350 + 1 - 5).
  const double k0 = static_cast<double>(d.lines[0] - 1);  // MAG2 message number of sample 0
  EXPECT_EQ(k0, 1.0);
  EXPECT_NEAR(d.data.raw_nT(0, 0), (158 + k0) * 100.0, 1e-9);
  EXPECT_NEAR(d.data.raw_nT(1, 0), -90 * 100.0, 1e-9);
  EXPECT_NEAR(d.data.raw_nT(2, 0), 346 * 100.0, 1e-9);
  // CURR.Curr in centiamperes, interpolated 95 ms after the previous CURR: 2.5 + 0.1 k - 0.005 A.
  const double k3 = static_cast<double>(d.lines[3] - 1);
  EXPECT_NEAR(d.data.aux(0, 3), (250 + 10 * k3 - 0.5) / 100.0, 1e-9);
  // UTC from Week / time of week less 18 leap seconds (the boot time in T).
  const double utc0 = 315964800.0 + week * 604800.0 + tow_ms0 / 1000.0 - 18.0;
  EXPECT_NEAR(d.data.time_s[0], utc0 + 1.005 + 0.1 * k0, 1e-6);
}

TEST(LogDataset, InstanceTopicAndChannelErrorsNameTheLog) {
  const LogTruth truth;
  const std::string path = WriteTemp("sim_px4b.ulg", testing::SimulatedPx4Log(truth, 48000.0));
  DatasetOptions o;
  o.reference = ReferenceSource::kUnknownConstant;
  o.log_instance = 1;
  EXPECT_THROW(LoadDataset(path, o), InputError);
  o.log_instance = 0;
  o.aux_columns = {"battery_status.no_such_field"};
  EXPECT_THROW(LoadDataset(path, o), InputError);
  o.aux_columns = {"battery_status[0].current_a"};
  EXPECT_EQ(LoadDataset(path, o).data.num_channels(), 1);
  o.telemetry_file = "power.csv";
  EXPECT_THROW(LoadDataset(path, o), InputError);
}

TEST(LogDataset, RealLogsRawByDefaultCorrectedOnlyWhenAsked) {
  const std::string dir = std::string(MAGCAL_LOG_DATA_DIR);
  DatasetOptions o;
  o.reference = ReferenceSource::kUnknownConstant;
  // sample_log_small.ulg: sensor_mag 1 (first x 0.4262048900127411 G, the independent reading).
  o.log_instance = 1;
  o.aux_columns = {"battery_status[1].current_a"};
  const LoadedDataset d = LoadDataset(dir + "/sample_log_small.ulg", o);
  ASSERT_GE(d.data.size(), 1);
  EXPECT_LE(d.data.size(), 6);
  // sample.ulg holds only sensor_combined (corrected on board): refused by default, read on
  // request.
  o = DatasetOptions();
  o.reference = ReferenceSource::kUnknownConstant;
  try {
    LoadDataset(dir + "/sample.ulg", o);
    ADD_FAILURE() << "read a corrected field as raw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already corrected on board"), std::string::npos);
  }
  o.log_topic = "sensor_combined";
  const LoadedDataset c = LoadDataset(dir + "/sample.ulg", o);
  EXPECT_EQ(c.data.size(), 17070);
  EXPECT_NEAR(c.data.raw_nT(0, 0), 0.1216617226600647e5, 1e-6);
  EXPECT_FALSE(c.warnings.empty());
}

TEST(LogDataset, ExportedParametersBesideTheLogs) {
  const LogTruth truth;
  const io::FlightLog log = io::ParseFlightLog(testing::SimulatedPx4Log(truth, 48000.0), "x");
  const auto rows = CompareWithLog(
      "# comment\n1\t1\tCAL_MAG0_XOFF\t0.12\t9\n1\t1\tCAL_MAG0_XSCALE\t1.01\t9\n", log);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(rows[0].in_log);
  EXPECT_FLOAT_EQ(rows[0].in_use, 0.1f);
  EXPECT_EQ(rows[0].exported, 0.12);
  EXPECT_FALSE(rows[1].in_log);
  // The simulated sensor's device_id 396809 is CAL_MAG0_ID's: slot 0.
  EXPECT_EQ(Px4CalibrationSlot(log, "sensor_mag[0].x"), 0);
  EXPECT_EQ(Px4CalibrationSlot(log, "sensor_mag[3].x"), -1);
  // sample_log_small.ulg: sensor_mag 1 is device 592905 (the independent reading); the slot is
  // the CAL_MAG<n> whose _ID holds it.
  const io::FlightLog real =
      io::ReadFlightLog(std::string(MAGCAL_LOG_DATA_DIR) + "/sample_log_small.ulg");
  const int slot = Px4CalibrationSlot(real, "sensor_mag[1].x");
  ASSERT_GE(slot, 0);
  EXPECT_EQ(real.parameters.at("CAL_MAG" + std::to_string(slot) + "_ID"), 592905);
}

}  // namespace
}  // namespace magcal::workflow
