// Staged calibration on the command line (`calibrate --prior/--fix`): a ground calibration, then
// only the current terms on flight data, as drone users work; and `track` started from a
// calibration file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>

#include "common/cli_fixture.h"
#include "common/realdata_gen.h"
#include "common/run_cli.h"
#include "magcal/core/angles.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/sha256.h"
#include "magcal/workflow/file/calibration_json.h"

namespace {

namespace fs = std::filesystem;
using magcal::SensorModel;
using magcal::testing::Csv;
using magcal::testing::Num;
namespace param = magcal::param;

using magcal::testing::Has;
using magcal::testing::Result;

class CliStaged : public magcal::testing::CliFixture {
 protected:
  /// A recording of the drone truth with `channels` (columns "<name>_A"); no channels: a ground
  /// recording with the motors off. Returns |B| at the place (nT).
  double RigCsv(const std::string& name, const std::vector<std::string>& channels, int samples,
                std::uint64_t seed, const SensorModel& truth) {
    magcal::testing::RigConfig c;
    c.seed = seed;
    c.samples = samples;
    c.channels = channels;
    const magcal::testing::RigData d = magcal::testing::MakeRig(c, truth);
    std::string header = "unix_s,bx_nT,by_nT,bz_nT";
    for (const auto& ch : channels) header += "," + ch + "_A";
    Write(name, Csv(header, samples, [&](int i) {
            std::string row = Num(d.unix_s[static_cast<std::size_t>(i)]);
            for (int a = 0; a < 3; ++a) row += "," + Num(d.raw_nT(a, i));
            for (std::size_t k = 0; k < channels.size(); ++k) {
              row += "," + Num(d.current_A(static_cast<Eigen::Index>(k), i));
            }
            return row;
          }));
    return d.field_nT;
  }
};

TEST_F(CliStaged, GroundThenFlightRecoversSWithShapeAndBiasHeld) {
  // Ground: motors off (no channel), many orientations: the shape and the bias.
  const double f_nT = RigCsv("ground.csv", {}, 6000, 11, magcal::testing::DroneTruth(0));
  const std::string ref = " --ref-constant " + Num(f_nT);
  Result r = Run("calibrate ground.csv --level constant" + ref + " -o ground.json");
  ASSERT_EQ(r.code, 0) << r.err;
  // Flight: the current varies; hold what the ground gave, fit only S.
  const SensorModel truth = magcal::testing::DroneTruth(1);
  RigCsv("flight.csv", {"i_bat"}, 1500, 12, truth);
  r = Run("calibrate flight.csv --aux i_bat_A" + ref +
          " --prior ground.json --fix shape,bias -o flight.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "Staged fit: prior ground.json (level constant")) << r.out;
  EXPECT_TRUE(Has(r.out, "held: scale,angles,bias")) << r.out;
  EXPECT_TRUE(Has(r.out, "(held)")) << r.out;
  const auto ground = magcal::workflow::ReadCalibrationJson(P("ground.json"));
  const auto flight = magcal::workflow::ReadCalibrationJson(P("flight.json"));
  const magcal::FitResult& g = ground.Selected();
  const magcal::FitResult& s = flight.Selected();
  // The held parameters are the prior's, bit for bit, with no σ; S is fitted, within 3σ.
  const Eigen::VectorXd gp = g.model.Pack(), sp = s.model.Pack();
  for (int j = 0; j < param::kFirstS; ++j) {
    EXPECT_EQ(sp[j], gp[j]) << j;
    EXPECT_FALSE(s.estimated[static_cast<std::size_t>(j)]) << j;
    EXPECT_EQ(s.sigma[j], 0.0) << j;
  }
  for (int a = 0; a < 3; ++a) {
    const int j = param::S(0, a);
    EXPECT_TRUE(s.estimated[static_cast<std::size_t>(j)]);
    ASSERT_GT(s.sigma[j], 0.0);
    EXPECT_NEAR(sp[j], truth.s_nT_per_unit(a, 0), 3 * s.sigma[j]) << "axis " << a;
  }
  // The file records the prior (name, SHA-256, level) and what was held.
  EXPECT_EQ(flight.meta.staged.prior_file, "ground.json");
  EXPECT_EQ(flight.meta.staged.prior_sha256.size(), 64u);
  EXPECT_EQ(flight.meta.staged.prior_sha256, magcal::io::Sha256HexOfFile(P("ground.json")));
  EXPECT_EQ(flight.meta.staged.prior_level, "constant");
  EXPECT_EQ(magcal::ToString(flight.meta.staged.hold), "scale,angles,bias");
  // Without the prior the shape and bias are held at nominal values (a = 1, bias 0): said so,
  // and the residual far above the floor is flagged.
  r = Run("calibrate flight.csv --aux i_bat_A" + ref + " --fix shape,bias -o nominal.json");
  EXPECT_TRUE(Has(r.err, "without --prior")) << r.err;
  EXPECT_TRUE(Has(r.out, "large_residual")) << r.out;
}

TEST_F(CliStaged, PriorChannelsMapByNameAndDroppedOnesAreNamed) {
  // A prior with two channels, i_esc (A) then i_bat (mA), each with its own S.
  SensorModel prior = magcal::testing::DroneTruth(2);
  prior.s_nT_per_unit.col(0) = Eigen::Vector3d(5, 6, 7);
  prior.s_nT_per_unit.col(1) = Eigen::Vector3d(0.035, -0.022, 0.048);  // nT/mA
  magcal::workflow::CalibrationFile pf =
      magcal::workflow::MakeTruthFile(prior, {"i_esc_A", "i_bat [mA]"}, {"A", "mA"});
  magcal::workflow::WriteCalibrationJson(pf, P("prior.json"));
  // Flight data with i_bat only, in A (the truth: 35, -22, 48 nT/A). With S held at the prior's,
  // i_bat's column must map by base name and convert per mA -> per A; the bias then comes out
  // at the truth (taken by position, i_esc's S would leave it hundreds of nT off).
  const SensorModel truth = magcal::testing::DroneTruth(1);
  RigCsv("flight.csv", {"i_bat"}, 1500, 5, truth);
  Result r =
      Run("calibrate flight.csv --aux i_bat_A --ref-constant 48000 --prior prior.json "
          "--fix channels -o out.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "i_esc_A")) << r.err;
  EXPECT_TRUE(Has(r.err, "its S is dropped")) << r.err;
  const auto out = magcal::workflow::ReadCalibrationJson(P("out.json"));
  EXPECT_EQ(out.meta.staged.dropped_prior_channels, (std::vector<std::string>{"i_esc_A"}));
  const magcal::FitResult& f = out.Selected();
  EXPECT_NEAR(f.model.s_nT_per_unit(0, 0), 35.0, 1e-12);
  EXPECT_NEAR(f.model.s_nT_per_unit(1, 0), -22.0, 1e-12);
  EXPECT_NEAR(f.model.s_nT_per_unit(2, 0), 48.0, 1e-12);
  for (int a = 0; a < 3; ++a) {
    const int j = param::kBiasX + a;
    EXPECT_NEAR(f.model.bias_nT[a], truth.bias_nT[a], 3 * f.sigma[j] + 1.0) << a;
  }
}

TEST_F(CliStaged, BadFixNamesAreRefusedListingTheValidOnes) {
  RigCsv("flight.csv", {"i_bat"}, 300, 3, magcal::testing::DroneTruth(1));
  Result r =
      Run("calibrate flight.csv --aux i_bat_A --ref-constant 48000 --fix bias_w_nT -o c.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(Has(r.err, "'bias_w_nT'")) << r.err;
  EXPECT_TRUE(Has(r.err, "bias_x_nT")) << r.err;
  EXPECT_TRUE(Has(r.err, "s_y_i_bat_A")) << r.err;
  EXPECT_FALSE(fs::exists(P("c.json")));
  r = Run("calibrate flight.csv --aux i_bat_A --ref-constant 48000 --fix rho_rad=abc -o c.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(Has(r.err, "not a finite number")) << r.err;
  // A value no sensor model holds is refused at the flag, not by the reader of the file written
  // with it (apply refused "scale factors must be positive").
  r = Run("calibrate flight.csv --aux i_bat_A --ref-constant 48000 --fix a=-1 -o c.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(Has(r.err, "--fix: fixed a = -1.000000: a scale factor must be > 0")) << r.err;
  EXPECT_FALSE(fs::exists(P("c.json")));
  r = Run("calibrate flight.csv --aux i_bat_A --ref-constant 48000 --fix rho_rad=2 -o c.json");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(Has(r.err, "within +/-pi/2")) << r.err;
  // A prior that is not a calibration file: bad data, exit 1, naming the file.
  Write("bad.json", "{\"schema\": 3}\n");
  r =
      Run("calibrate flight.csv --aux i_bat_A --ref-constant 48000 --prior bad.json --fix bias "
          "-o c.json");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_TRUE(Has(r.err, "bad.json")) << r.err;
  EXPECT_FALSE(fs::exists(P("c.json")));
}

// A fast flight along a parallel across the date line: the positions (GPS at 5 Hz, height in
// metres) are in the telemetry file only, merged onto the magnetometer's 10 Hz times.
TEST_F(CliStaged, ModelReferenceTakesPositionsFromTheTelemetryFile) {
  constexpr double kDeg = magcal::kRadPerDeg;
  const magcal::field::MagneticModel igrf = magcal::field::MagneticModel::BuiltinOrFile("igrf");
  const SensorModel truth = magcal::testing::DroneTruth(1);
  const double t0 = 1735689600.0;  // 2025-01-01
  const int n = 3000;
  auto lon_at = [](double s) {  // 170°E to 170°W in 300 s, written in [-180, 180)
    const double lon = 170.0 + 20.0 * s / 300.0;
    return lon >= 180.0 ? lon - 360.0 : lon;
  };
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  std::string mag = "unix_s,bx_nT,by_nT,bz_nT\n", tel = "unix_s,i_bat_A,lat_deg,lon_deg,alt_m\n";
  auto current = [](double s) { return 12.0 + 15.0 * std::abs(std::sin(0.13 * s)); };
  for (int i = 0; i <= n / 2; ++i) {  // telemetry every 0.2 s, covering the whole span
    const double s = 0.2 * i;
    tel += Num(t0 + s) + "," + Num(current(s)) + ",-40," + Num(lon_at(s)) + ",450\n";
  }
  for (int i = 0; i < n; ++i) {
    const double s = 0.1 * i + 0.05;  // between telemetry rows
    const auto e =
        igrf.Evaluate(magcal::DecimalYearFromUnix(t0 + s), {-40 * kDeg, lon_at(s) * kDeg, 0.45});
    Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    const Eigen::Vector3d body =
        q.toRotationMatrix().transpose() * Eigen::Vector3d(e.x_nT, e.y_nT, e.z_nT);
    Eigen::VectorXd u(1);
    u[0] = current(s);
    const Eigen::Vector3d raw =
        truth.Distort(body, u) + 20.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    mag += Num(t0 + s) + "," + Num(raw.x()) + "," + Num(raw.y()) + "," + Num(raw.z()) + "\n";
  }
  Write("mag.csv", mag);
  Write("tel.csv", tel);
  Result r = Run("calibrate mag.csv --telemetry tel.csv --aux i_bat_A --ref-model igrf -o c.json");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  const auto cal = magcal::workflow::ReadCalibrationJson(P("c.json"));
  EXPECT_EQ(cal.meta.position_columns, (std::vector<std::string>{"lat_deg", "lon_deg", "alt_m"}));
  EXPECT_EQ(cal.meta.position_units, "deg,m");
  const magcal::FitResult& f = cal.Selected();
  // At the noise floor (20 nT per axis) and at the truth: the positions were merged by time,
  // across the date line, with the height in metres.
  EXPECT_LT(f.rmse_all_nT, 24.0);
  EXPECT_NEAR(f.model.a, truth.a, 4 * f.sigma[param::kA]);
  EXPECT_NEAR(f.model.bias_nT.x(), truth.bias_nT.x(), 4 * f.sigma[param::kBiasX]);
  // Positions in neither file: the error says where it looked.
  Write("tel2.csv", "unix_s,i_bat_A\n" + Num(t0) + ",1\n" + Num(t0 + 400) + ",1\n");
  r = Run("calibrate mag.csv --telemetry tel2.csv --aux i_bat_A --ref-model igrf -o c2.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "nor in the telemetry file")) << r.err;
  EXPECT_FALSE(fs::exists(P("c2.json")));
}

// A simulated pass carries its channels' unit in the column names: calibrate records it and a
// PX4 export converts it without --comp-unit.
TEST_F(CliStaged, SimulatedChannelsCarryTheirUnit) {
  ASSERT_EQ(Run("simulate --duration 1500 -o pass.csv").code, 0);
  Result r = Run("calibrate pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT -o cal.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto cal = magcal::workflow::ReadCalibrationJson(P("cal.json"));
  EXPECT_EQ(cal.meta.channel_names, (std::vector<std::string>{"i_px", "i_nx", "i_py", "i_ny"}));
  EXPECT_EQ(cal.meta.channel_units, (std::vector<std::string>(4, "A")));
  r = Run("export cal.json --format px4 --comp-channel i_py -o px4.params");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(P("px4.params"));
  std::string line;
  double xcomp = std::nan("");
  while (std::getline(in, line)) {
    const auto at = line.find("CAL_MAG0_XCOMP\t");
    if (at != std::string::npos) xcomp = std::stod(line.substr(at + 15));
  }
  // PX4: gauss per kA, subtracted: -S_x (nT/A) x 1000 A/kA / 1e5 nT/G.
  EXPECT_NEAR(xcomp, -cal.Selected().model.s_nT_per_unit(0, 2) / 100.0, 1e-6);
  // apply finds the channels the same way (i_py for i_py_A).
  EXPECT_EQ(Run("apply cal.json pass.csv -o applied.csv").code, 0);
}

/// The last row of a track CSV: column name -> value.
std::map<std::string, double> LastTrackRow(const std::string& path) {
  magcal::io::CsvReader in(path);
  std::map<std::string, double> row;
  const std::vector<std::string> names = in.header();
  while (in.Next()) {
    for (std::size_t c = 0; c + 1 < names.size(); ++c) {
      row[names[c]] = in.Number(static_cast<int>(c));
    }
  }
  return row;
}

TEST_F(CliStaged, TrackWarmupInSecondsOfDataTime) {
  ASSERT_EQ(Run("simulate --rate 2 --duration 800 -o pass.csv").code, 0);
  const std::string base = "track pass.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT ";
  Result r = Run(base + "--warmup 250s --rate 0 -o t.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  // 250 s at 2 Hz: 500 samples; the first row is the warm-up's last sample.
  EXPECT_TRUE(Has(r.err, "warm-up fit of the first 500 samples (250 s)")) << r.err;
  magcal::io::CsvReader in(P("t.csv"));
  const int sample = in.RequireColumn("sample");
  ASSERT_TRUE(in.Next());
  EXPECT_EQ(in.Number(sample), 499);
  r = Run(base + "--warmup 400 --rate 0 -o t.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "warm-up fit of the first 400 samples;")) << r.err;
  EXPECT_EQ(Run(base + "--warmup 10x -o t2.csv").code, 2);
  EXPECT_EQ(Run(base + "--warmup 1.5 -o t2.csv").code, 2);
  EXPECT_FALSE(fs::exists(P("t2.csv")));
}

TEST_F(CliStaged, TrackStartsFromACalibrationFileReadTheSameWay) {
  ASSERT_EQ(Run("simulate --seed 3 --duration 3000 -o a.csv").code, 0);
  ASSERT_EQ(Run("simulate --seed 4 --duration 3000 --start 2010-12-01T06:00:00Z -o b.csv").code, 0);
  // The calibration lists the channels in another order than the data's columns.
  Result r = Run("calibrate a.csv --aux i_ny,i_py,i_nx,i_px --ref-column bref_nT -o cal.json");
  ASSERT_EQ(r.code, 0) << r.err;
  // Nothing but the calibration file: columns, channels and reference come from it.
  r = Run("track b.csv --prior cal.json -o t.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.err, "started from prior")) << r.err;
  // --aux in the data's order: the prior's S map by name; the filter ends at the truth.
  r = Run("track b.csv --prior cal.json --aux i_px,i_nx,i_py,i_ny -o t2.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto truth = magcal::workflow::ReadCalibrationJson(P("b.truth.json"));
  const SensorModel& m = truth.Selected().model;
  const std::vector<std::string> names = SensorModel::ParameterNames(truth.meta.channel_names);
  const Eigen::VectorXd t = m.Pack();
  for (const auto& row : {LastTrackRow(P("t.csv")), LastTrackRow(P("t2.csv"))}) {
    for (std::size_t j = param::kBiasX; j < names.size(); ++j) {
      ASSERT_EQ(row.count(names[j]), 1u) << names[j];
      EXPECT_NEAR(row.at(names[j]), t[static_cast<Eigen::Index>(j)],
                  4 * row.at("sigma_" + names[j]))
          << names[j];
    }
  }
  // A prior channel the data lack is refused (the filter would lose its S), nothing written.
  r = Run("track b.csv --prior cal.json --aux i_px,i_nx,i_py -o t3.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "i_ny")) << r.err;
  EXPECT_FALSE(fs::exists(P("t3.csv")));
}

}  // namespace
