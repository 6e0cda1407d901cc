// magcal simulate --misalignment-deg -> calibrate --vector -> apply, end to end: the alignment
// in the calibration file against the truth file's, the refusal (exit 1, nothing written) of
// quaternions read in the wrong convention, and the usage errors of the attitude flags.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "common/run_cli.h"
#include "common/temp_dir.h"
#include "magcal/io/csv_reader.h"
#include "magcal/workflow/file/calibration_json.h"

namespace magcal {
namespace {

const std::string kAttitude =
    " --aux i_px,i_nx,i_py,i_ny --ref-model igrf --time-column unix_s"
    " --position-columns ecef_x_km,ecef_y_km,ecef_z_km --vector --attitude-frame teme"
    " --attitude-columns q_teme_from_body_w,q_teme_from_body_x,q_teme_from_body_y,"
    "q_teme_from_body_z";

testing::CliResult Magcal(const testing::TempDir& dir, const std::string& args) {
  testing::CliOptions o;
  o.workdir = dir.File("");
  return testing::RunCli(args, o);
}

TEST(CliVector, RecoversTheSimulatedMisalignmentWithinThreeSigma) {
  testing::TempDir dir;
  ASSERT_EQ(Magcal(dir, "simulate --duration 6000 --misalignment-deg 1,-0.8,0.7 -o sim.csv").status,
            0);
  const testing::CliResult r = Magcal(dir, "calibrate sim.csv" + kAttitude + " -o vec.json");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("Alignment (sensor from body"), std::string::npos) << r.out;
  const workflow::CalibrationFile fit = workflow::ReadCalibrationJson(dir.File("vec.json"));
  const workflow::CalibrationFile truth = workflow::ReadCalibrationJson(dir.File("sim.truth.json"));
  const Alignment& a = fit.Selected().alignment;
  const Alignment& t = truth.Selected().alignment;
  ASSERT_TRUE(a.estimated && t.estimated);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(a.rotation_rad[k] - t.rotation_rad[k]), 3 * a.rotation_sigma_rad[k]) << k;
  }
  EXPECT_EQ(a.reference_frame, "teme");
  // apply writes the body-frame field.
  ASSERT_EQ(Magcal(dir, "apply vec.json sim.csv -o cal.csv").status, 0);
  io::CsvReader in(dir.File("cal.csv"));
  EXPECT_GE(in.FindColumn("bx_cal_body_nT"), 0);
}

TEST(CliVector, WrongConventionExitsOneAndWritesNothing) {
  testing::TempDir dir;
  ASSERT_EQ(Magcal(dir, "simulate --duration 2000 --misalignment-deg 1,-0.8,0.7 -o sim.csv").status,
            0);
  const testing::CliResult r =
      Magcal(dir, "calibrate sim.csv" + kAttitude + " --attitude-convention ref-to-body -o v.json");
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("attitude_mismatch"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'scalar-first,body-to-ref,hamilton' the quaternions fit far better"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir.File("v.json")));
}

TEST(CliVector, UsageErrorsOfTheAttitudeFlags) {
  testing::TempDir dir;
  ASSERT_EQ(Magcal(dir, "simulate --duration 200 -o sim.csv").status, 0);
  const std::string base =
      "calibrate sim.csv --ref-model igrf --time-column unix_s "
      "--position-columns ecef_x_km,ecef_y_km,ecef_z_km";
  EXPECT_EQ(Magcal(dir, base + " --vector").status, 2);                    // no --attitude-columns
  EXPECT_EQ(Magcal(dir, base + " --attitude-columns a,b,c,d").status, 2);  // without --vector
  EXPECT_EQ(Magcal(dir, "calibrate sim.csv" + kAttitude + " --attitude-frame j2000").status, 2);
  EXPECT_EQ(
      Magcal(dir, "calibrate sim.csv" + kAttitude + " --attitude-convention wxyz,left").status, 2);
  // The combinations the vector fit does not implement: usage errors naming the reason.
  for (const char* extra :
       {" --loss huber", " --bins day", " --drift", " --fix bias", " --temperature-scale i_px"}) {
    const testing::CliResult r = Magcal(dir, "calibrate sim.csv" + kAttitude + extra);
    EXPECT_EQ(r.status, 2) << extra << ": " << r.err;
    EXPECT_NE(r.err.find("--vector"), std::string::npos) << extra << ": " << r.err;
  }
  EXPECT_NE(
      Magcal(dir, "calibrate sim.csv" + kAttitude + " --loss huber").err.find("not implemented"),
      std::string::npos);
}

TEST(CliVector, EveryLevelWithLevelAllTheFullOneSelected) {
  testing::TempDir dir;
  ASSERT_EQ(Magcal(dir, "simulate --duration 6000 --misalignment-deg 1,-0.8,0.7 -o sim.csv").status,
            0);
  const testing::CliResult r =
      Magcal(dir, "calibrate sim.csv" + kAttitude + " --level all -o all.json");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const workflow::CalibrationFile fit = workflow::ReadCalibrationJson(dir.File("all.json"));
  const workflow::CalibrationFile truth = workflow::ReadCalibrationJson(dir.File("sim.truth.json"));
  ASSERT_EQ(fit.levels.size(), 4u);
  for (const FitResult& l : fit.levels) {
    EXPECT_TRUE(l.alignment.estimated) << ToString(l.level);
    EXPECT_GT(l.alignment.vector_rmse_nT, 0.0) << ToString(l.level);
  }
  // The vector residual falls with the level; BIC picks the full model, whose rotation is the
  // truth's within 3σ.
  EXPECT_GT(fit.levels[0].alignment.vector_rmse_nT, 2 * fit.levels[3].alignment.vector_rmse_nT);
  EXPECT_EQ(fit.Selected().level, ModelLevel::kFull);
  const Alignment& a = fit.Selected().alignment;
  const Alignment& t = truth.Selected().alignment;
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(a.rotation_rad[k] - t.rotation_rad[k]), 3 * a.rotation_sigma_rad[k]) << k;
  }
}

}  // namespace
}  // namespace magcal
