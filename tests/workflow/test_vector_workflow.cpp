// The attitude-aided vector calibration through the workflow: attitude columns read in a stated
// convention, reference vectors in NED and TEME, the alignment in the calibration file, apply
// giving the body-frame field, and the model terms apply must not ignore.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "common/temp_dir.h"
#include "magcal/core/angles.h"
#include "magcal/core/attitude.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/csv_writer.h"
#include "magcal/sim/simulator.h"
#include "magcal/workflow/apply/apply.h"
#include "magcal/workflow/calibrate/calibration_summary.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_json.h"
#include "magcal/workflow/simulate/pass_config_json.h"
#include "magcal/workflow/simulate/simulated_csv.h"

namespace magcal::workflow {
namespace {

constexpr double kDeg = kRadPerDeg;

sim::SimulatedPass Pass(double misalignment_deg, double noise_nT, double duration_s = 9000) {
  sim::PassConfig c;
  c.seed = 11;
  c.duration_s = duration_s;
  c.noise_nT = noise_nT;
  c.quantization_nT = noise_nT > 0 ? 128 : 0;
  c.misalignment_deg = Eigen::Vector3d(-0.4, 0.9, 0.5).normalized() * misalignment_deg;
  return sim::SimulatePass(c);
}

std::string WritePass(const sim::SimulatedPass& pass, const testing::TempDir& dir) {
  const std::string p = dir.File("pass.csv");
  io::AtomicOutputFile out(p);
  WriteSimulatedCsv(pass, out);
  out.Commit();
  return p;
}

DatasetOptions AttitudeOptions(const sim::SimulatedPass& pass) {
  DatasetOptions o;
  o.aux_columns = pass.data.aux_names;
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  o.time_column = "unix_s";
  o.position_columns = {"ecef_x_km", "ecef_y_km", "ecef_z_km"};
  o.attitude_columns = {"q_teme_from_body_w", "q_teme_from_body_x", "q_teme_from_body_y",
                        "q_teme_from_body_z"};
  o.attitude_frame = "teme";
  return o;
}

TEST(VectorWorkflow, SimulatedCsvCalibratesToTheMisalignment) {
  const sim::SimulatedPass pass = Pass(1.5, 60);
  testing::TempDir dir;
  const LoadedDataset d = LoadDataset(WritePass(pass, dir), AttitudeOptions(pass));
  ASSERT_EQ(d.attitude.size(), pass.data.size());
  EXPECT_EQ(d.attitude.frame, "teme");
  // The model's vectors in TEME are the simulation's (same model, same Earth rotation).
  EXPECT_LT((d.attitude.b_ref_nT - pass.b_teme_nT).cwiseAbs().maxCoeff(), 1e-3);
  VectorFitOptions opt;
  const VectorFitResult v = CalibrateVector(d.data, d.attitude, opt);
  ASSERT_TRUE(v.fit.summary.IsUsable()) << v.fit.summary.message;
  const Eigen::Matrix3d err =
      v.fit.alignment.SensorFromBody() *
      Eigen::AngleAxisd(pass.misalignment_rad.norm(), pass.misalignment_rad.normalized())
          .toRotationMatrix()
          .transpose();
  EXPECT_LT(Eigen::AngleAxisd(err).angle() / kDeg, 0.05);
  // The file carries it, bit for bit.
  CalibrationFile file = MakeCalibrationFile(d.meta, {v.fit}, 0);
  const CalibrationFile back = CalibrationFromJsonText(CalibrationToJsonText(file), "mem");
  const Alignment& a = back.levels[0].alignment;
  ASSERT_TRUE(a.estimated);
  EXPECT_EQ(a.rotation_rad, v.fit.alignment.rotation_rad);
  EXPECT_EQ(a.rotation_sigma_rad, v.fit.alignment.rotation_sigma_rad);
  EXPECT_EQ(a.reference_frame, "teme");
  EXPECT_EQ(a.attitude_convention, "scalar-first,body-to-ref,hamilton");
  // The summary states the alignment instead of the magnitude-only caveat.
  const std::string s = FormatCalibrationSummary(back);
  EXPECT_EQ(s.find("cannot see a"), std::string::npos) << s;
  EXPECT_NE(s.find("Alignment (sensor from body"), std::string::npos);
  CalibrationFile scalar = back;
  scalar.levels[0].alignment = Alignment{};
  EXPECT_NE(FormatCalibrationSummary(scalar).find("cannot see a"), std::string::npos);
}

TEST(VectorWorkflow, AttitudeReadInTheWrongOrderIsRefused) {
  const sim::SimulatedPass pass = Pass(1.5, 60, 3000);
  testing::TempDir dir;
  DatasetOptions o = AttitudeOptions(pass);
  o.attitude_convention = "scalar-last";  // the file is scalar-first
  o.attitude_columns = {"q_teme_from_body_x", "q_teme_from_body_y", "q_teme_from_body_z",
                        "q_teme_from_body_w"};  // named right, so only the order claim is wrong
  const LoadedDataset right = LoadDataset(WritePass(pass, dir), o);
  // Named in x,y,z,w order with scalar-last: the same quaternions as the default reading.
  const VectorFitResult ok = CalibrateVector(right.data, right.attitude, {});
  EXPECT_TRUE(ok.fit.summary.IsUsable());
  o.attitude_columns = AttitudeOptions(pass).attitude_columns;  // w,x,y,z read as scalar-last
  const LoadedDataset wrong = LoadDataset(WritePass(pass, dir), o);
  const VectorFitResult bad = CalibrateVector(wrong.data, wrong.attitude, {});
  EXPECT_EQ(bad.fit.summary.status, FitStatus::kRefused);
  ASSERT_TRUE(bad.fit.HasErrors());
}

TEST(VectorWorkflow, NedReferenceVectorsMatchTheModelsNedSynthesis) {
  // A drone over Ann Arbor: geodetic positions, PX4-convention attitude (body FRD to NED).
  testing::TempDir dir;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const field::MagneticModel model = field::MagneticModel::Builtin("igrf");
  SensorModel truth = SensorModel::Identity();
  truth.a = 1.02;
  truth.b = 0.97;
  truth.rho = 0.02;
  truth.bias_nT = Eigen::Vector3d(800, -1200, 400);
  const Eigen::Matrix3d mis =
      Eigen::AngleAxisd(2.0 * kDeg, Eigen::Vector3d(0.3, -0.2, 0.93).normalized())
          .toRotationMatrix();
  std::string csv = "unix_s,lat_deg,lon_deg,alt_m,mx_nT,my_nT,mz_nT,qw,qx,qy,qz\n";
  const int n = 400;
  Eigen::Matrix3Xd b_ned(3, n);
  for (int i = 0; i < n; ++i) {
    const double t = 1767225600.0 + i;  // 2026-01-01
    const double lat = 42.28 + 1e-4 * i, lon = -83.74, alt_m = 300.0 + i;
    Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, DecimalYearFromUnix(t));
    b_ned.col(i) = model.FieldNedMany(y, Eigen::VectorXd::Constant(1, lat * kDeg),
                                      Eigen::VectorXd::Constant(1, lon * kDeg),
                                      Eigen::VectorXd::Constant(1, alt_m / 1000.0));
    const Eigen::Vector3d b_body = q.conjugate() * Eigen::Vector3d(b_ned.col(i));
    const Eigen::Vector3d raw = truth.Distort(mis * b_body, Eigen::VectorXd());
    std::string line;
    for (double v : {t, lat, lon, alt_m, raw[0], raw[1], raw[2], q.w(), q.x(), q.y(), q.z()}) {
      if (!line.empty()) line += ',';
      io::AppendNumber(&line, v);
    }
    csv += line + "\n";
  }
  DatasetOptions o;
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  o.attitude_columns = {"qw", "qx", "qy", "qz"};
  const LoadedDataset d = LoadDataset(dir.Write("drone.csv", csv), o);
  EXPECT_EQ(d.attitude.frame, "ned");
  EXPECT_LT((d.attitude.b_ref_nT - b_ned).cwiseAbs().maxCoeff(), 1e-6);
  VectorFitOptions opt;
  opt.scalar.level = ModelLevel::kConstant;
  const VectorFitResult v = CalibrateVector(d.data, d.attitude, opt);
  ASSERT_TRUE(v.fit.summary.IsUsable()) << v.fit.summary.message;
  EXPECT_LT((v.fit.alignment.SensorFromBody() - mis).norm(), 1e-8);
  EXPECT_NEAR(v.fit.model.a, truth.a, 1e-9);
  EXPECT_NEAR(v.fit.model.bias_nT.x(), truth.bias_nT.x(), 1e-5);
}

/// Applies `cal` to the simulated CSV of `pass`; returns the reader of the output.
std::unique_ptr<io::CsvReader> ApplyToPass(const CalibrationFile& cal,
                                           const sim::SimulatedPass& pass,
                                           const testing::TempDir& dir) {
  io::CsvReader in(WritePass(pass, dir));
  io::AtomicOutputFile out(dir.File("out.csv"));
  ApplyCalibration(cal, in, out);
  out.Commit();
  return std::make_unique<io::CsvReader>(dir.File("out.csv"));
}

TEST(VectorWorkflow, ApplyWithTheAlignmentGivesTheBodyField) {
  const sim::SimulatedPass pass = Pass(1.5, 0, 300);
  testing::TempDir dir;
  CalibrationFile cal = MakeTruthFile(pass.truth, pass.data.aux_names, {});
  cal.levels[0].alignment.estimated = true;
  cal.levels[0].alignment.rotation_rad = pass.misalignment_rad;
  auto r = ApplyToPass(cal, pass, dir);
  const int cx = r->RequireColumn("bx_cal_body_nT");
  Eigen::Index i = 0;
  while (r->Next()) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r->Number(cx + k), pass.b_body_nT(k, i), 2e-3);
    ++i;
  }
  EXPECT_EQ(i, pass.data.size());
}

TEST(VectorWorkflow, ApplyUsesTheTemperatureScaleAndRefusesATimeShift) {
  sim::PassConfig c;
  c.duration_s = 300;
  c.noise_nT = 0;
  c.quantization_nT = 0;
  c.temperature_swing_degC = 40;
  c.temperature_period_s = 600;
  c.temperature_scale_per_degC = Eigen::Vector3d(200e-6, -150e-6, 100e-6);
  const sim::SimulatedPass pass = sim::SimulatePass(c);
  testing::TempDir dir;
  CalibrationFile cal = MakeTruthFile(pass.truth, pass.data.aux_names, {});
  cal.levels[0].temperature_channel = c.temperature_channel_name;
  cal.levels[0].temperature_reference_degC = pass.temperature_reference_degC;
  cal.levels[0].temperature_scale_per_degC = pass.temperature_scale_per_degC;
  auto r = ApplyToPass(cal, pass, dir);
  const int cx = r->RequireColumn("bx_cal_nT");
  Eigen::Index i = 0;
  while (r->Next()) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(r->Number(cx + k), pass.b_sensor_nT(k, i), 2e-3);
    ++i;
  }
  cal.levels[0].time_shift_s = 0.35;
  io::CsvReader in(WritePass(pass, dir));
  io::AtomicOutputFile out(dir.File("o2.csv"));
  try {
    ApplyCalibration(cal, in, out);
    ADD_FAILURE() << "a time shift was ignored";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("time shift tau = 0.35"), std::string::npos);
  }
}

TEST(VectorWorkflow, PassConfigCarriesTheTermsAndTheMisalignment) {
  sim::PassConfig c;
  c.time_shift_s = 0.35;
  c.temperature_swing_degC = 40;
  c.temperature_scale_per_degC = Eigen::Vector3d(2e-4, -1e-4, 5e-5);
  c.temperature_offset_nT_per_degC = Eigen::Vector3d(3, -2, 1);
  c.temperature_channel_name = "t_mag_degC";
  c.misalignment_deg = Eigen::Vector3d(1, -0.5, 0.25);
  const sim::PassConfig b = PassConfigFromJsonText(PassConfigToJsonText(c), "mem");
  EXPECT_EQ(b.time_shift_s, c.time_shift_s);
  EXPECT_EQ(b.temperature_swing_degC, c.temperature_swing_degC);
  EXPECT_EQ(b.temperature_scale_per_degC, c.temperature_scale_per_degC);
  EXPECT_EQ(b.temperature_offset_nT_per_degC, c.temperature_offset_nT_per_degC);
  EXPECT_EQ(b.temperature_channel_name, c.temperature_channel_name);
  EXPECT_EQ(b.misalignment_deg, c.misalignment_deg);
}

TEST(VectorWorkflow, ParameterCountCountsTheTermsAndTheAlignment) {
  FitResult r;
  r.level = ModelLevel::kConstant;
  r.estimated.assign(9, true);
  r.model = SensorModel::Identity();
  r.time_shift_sigma_s = 0.01;
  r.temperature_scale_sigma_per_degC = Eigen::Vector3d(1e-6, 1e-6, 0);  // k_z held
  r.alignment.estimated = true;
  CalibrationFile f = MakeCalibrationFile({}, {r}, 0);
  const std::string t = FormatAccuracyTable(f);
  EXPECT_NE(t.find("constant *         15"), std::string::npos) << t;  // 9 + 1 + 2 + 3
}

}  // namespace
}  // namespace magcal::workflow
