// The magcal command line end to end: every subcommand, its failures (exit code, message, no
// output file left behind), and simulate -> calibrate -> apply -> validate on seeded passes.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/cli_fixture.h"
#include "common/run_cli.h"
#include "magcal/io/csv_reader.h"
#include "magcal/workflow/file/calibration_json.h"

namespace {

namespace fs = std::filesystem;

using magcal::testing::ReadAll;
using magcal::testing::Result;

class Cli : public magcal::testing::CliFixture {
 protected:
  Cli() : CliFixture(magcal::testing::WorkDir::kSubdirectory) {}
  /// A small valid data file: a bias-only sensor over a few directions at |B| = 48500 nT.
  std::string GroundCsv(const std::string& name) {
    std::string s = "time,bx,by,bz\n";
    const double r = 48500;
    for (int i = 0; i < 60; ++i) {
      const double th = 0.37 * i, ph = 0.11 * i;
      s += std::to_string(i) + "," + std::to_string(r * std::cos(th) * std::cos(ph) + 1500) + "," +
           std::to_string(r * std::sin(th) * std::cos(ph) - 800) + "," +
           std::to_string(r * std::sin(ph) + 300) + "\n";
    }
    return Write(name, s);
  }
};

bool Has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

TEST_F(Cli, HelpAndVersion) {
  for (const char* sub : {"simulate", "calibrate", "apply", "validate", "demo"}) {
    const Result r = Run(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_TRUE(Has(r.out, "--help")) << sub << ": " << r.out;
  }
  const Result v = Run("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_TRUE(Has(v.out, "magcal ")) << v.out;
}

// `magcal report` runs its helper program (beside the executable, or in the installed helper
// directory): without it, the command fails saying what is missing and where it looked.
TEST_F(Cli, ReportWithoutItsHelperProgramSaysWhatIsMissing) {
  const fs::path alone = dir_ / "alone";
  fs::create_directory(alone);
  fs::copy_file(MAGCAL_CLI_PATH, alone / "magcal");
  const std::string cal = Write("cal.json", "{}"), data = GroundCsv("g.csv");
  const std::string err = (dir_ / "err.txt").string();
  const std::string cmd = "'" + (alone / "magcal").string() + "' report '" + cal + "' '" + data +
                          "' -o '" + P("rep") + "' 2> '" + err + "'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const std::string text = ReadAll(err);
  EXPECT_NE(text.find("cannot run the program magcal-report"), std::string::npos) << text;
  EXPECT_NE(text.find((alone / "magcal-report").string()), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(P("rep")));
}

TEST_F(Cli, UsageErrorsExitTwo) {
  GroundCsv("g.csv");
  Result r = Run("calibrate g.csv --ref-constant 48500 --no-such-flag -o cal.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "--no-such-flag")) << r.err;
  r = Run("calibrate g.csv -o cal.json");  // no reference given
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "no reference magnitude")) << r.err;
  r = Run("calibrate g.csv --ref-constant 48500 --ref-unknown -o cal.json");
  EXPECT_EQ(r.code, 2);
  r = Run("calibrate g.csv --ref-constant abc -o cal.json");  // malformed flag value
  EXPECT_EQ(r.code, 2);
  r = Run("calibrate g.csv --ref-constant 48500 --level everything -o cal.json");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "bias, bias-scale, constant, full or all")) << r.err;
  r = Run("simulate --start yesterday -o p.csv");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(Entries(), std::vector<std::string>{"g.csv"});
}

TEST_F(Cli, BadDataFailsWithPlaceAndLeavesNoOutput) {
  struct Case {
    const char* name;
    std::string text;
    std::vector<std::string> expect;
    std::string flags;
  };
  const std::string ok_rows = "30000,100,200\n100,30000,-200\n-200,100,30000\n";
  const std::vector<Case> cases = {
      {"malformed.csv",
       "bx,by,bz\n" + ok_rows + "30000,1x0,5\n",
       {"malformed.csv:5:", "by (column 2)", "malformed number '1x0'"},
       ""},
      {"missing.csv", "bx,by,q\n1,2,3\n", {"missing.csv", "missing field columns"}, ""},
      {"missing_aux.csv", "bx,by,bz\n" + ok_rows, {"missing column 'i_px'"}, "--aux i_px"},
      {"nan.csv",
       "bx,by,bz\n" + ok_rows + "30000,NaN,5\n",
       {"nan.csv:5:", "by (column 2)", "not finite"},
       ""},
      {"unequal.csv",
       "bx,by,bz\n" + ok_rows + "30000,5\n",
       {"unequal.csv:5:", "2 fields", "header has 3"},
       ""},
      {"gauss.csv",
       "bx,by,bz\n0.3,0.1,0.2\n0.1,0.3,-0.2\n-0.2,0.1,0.3\n",
       {"gauss.csv", "almost certainly gauss", "--units G"},
       "--units nT"},
      {"contradiction.csv", "bx_uT,by_uT,bz_uT\n30,1,2\n", {"contradictory units"}, "--units nT"},
      {"empty.csv", "", {"empty.csv", "empty"}, ""},
      {"header_only.csv", "bx,by,bz\n", {"header_only.csv", "no data rows"}, ""},
  };
  for (const auto& c : cases) {
    Write(c.name, c.text);
    const Result r = Run(std::string("calibrate ") + c.name + " --ref-constant 48500 " + c.flags +
                         " -o cal.json");
    EXPECT_EQ(r.code, 1) << c.name << ": " << r.err;
    for (const auto& e : c.expect) EXPECT_TRUE(Has(r.err, e)) << c.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(P("cal.json"))) << c.name;
  }
  // Nothing but the inputs in the directory: no output, no temporary.
  EXPECT_EQ(Entries().size(), cases.size());
}

TEST_F(Cli, ApplyAndValidateFailuresLeaveNoOutput) {
  ASSERT_EQ(Run("simulate --seed 3 --duration 300 -o p.csv").code, 0);
  ASSERT_EQ(Run("calibrate p.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT -o cal.json").code,
            0);
  // Copy the file with one more row whose bx_nT (third column) is not a number.
  std::string text = ReadAll(P("p.csv"));
  std::string last = text.substr(text.rfind('\n', text.size() - 2) + 1);
  const std::size_t c2 = last.find(',', last.find(',') + 1);
  const std::size_t c3 = last.find(',', c2 + 1);
  text += last.substr(0, c2 + 1) + "1.2.3" + last.substr(c3);
  Write("bad.csv", text);
  Result r = Run("apply cal.json bad.csv -o out.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "bad.csv:302:")) << r.err;  // header + 300 rows, then the bad one
  EXPECT_TRUE(Has(r.err, "bx_nT (column 3)")) << r.err;
  EXPECT_FALSE(fs::exists(P("out.csv")));
  Write("cut.csv", "bx_nT,by_nT,bz_nT\n1,2,3\n");
  r = Run("apply cal.json cut.csv -o out.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "missing column 'i_px'")) << r.err;
  EXPECT_FALSE(fs::exists(P("out.csv")));
  Write("notjson.json", "{");
  r = Run("apply notjson.json p.csv -o out.csv");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "malformed JSON")) << r.err;
  r = Run("validate cal.json p.csv nope.csv -o table.txt");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "nope.csv")) << r.err;
  EXPECT_FALSE(fs::exists(P("table.txt")));
}

TEST_F(Cli, SimulateWritesCsvAndTruthAndHonoursConfig) {
  Write("cfg.json", "{\"duration_s\": 120, \"rate_hz\": 2, \"truth\": {\"bias_nT\": [1, 2, 3]}}");
  const Result r = Run("simulate --config cfg.json --seed 9 -o pass.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const magcal::workflow::CalibrationFile t =
      magcal::workflow::ReadCalibrationJson(P("pass.truth.json"));
  EXPECT_EQ(t.meta.kind, magcal::workflow::CalibrationKind::kTruth);
  EXPECT_EQ(t.Selected().model.bias_nT, Eigen::Vector3d(1, 2, 3));
  magcal::io::CsvReader csv(P("pass.csv"));
  for (const char* c : {"time_utc", "unix_s", "bx_nT", "i_px_A", "i_ny_A", "bref_nT", "ecef_x_km",
                        "lat_deg", "alt_km", "bx_true_nT"}) {
    EXPECT_GE(csv.FindColumn(c), 0) << c;
  }
  std::size_t n = 0;
  while (csv.Next()) ++n;
  EXPECT_EQ(n, 240u);  // 120 s at 2 Hz
  // The same seed gives the same file; another seed does not.
  ASSERT_EQ(Run("simulate --config cfg.json --seed 9 -o again.csv --truth again.json").code, 0);
  EXPECT_EQ(ReadAll(P("pass.csv")), ReadAll(P("again.csv")));
  ASSERT_EQ(Run("simulate --config cfg.json --seed 10 -o other.csv").code, 0);
  EXPECT_NE(ReadAll(P("pass.csv")), ReadAll(P("other.csv")));
  Write("typo.json", "{\"duraton_s\": 120}");
  const Result bad = Run("simulate --config typo.json -o x.csv");
  EXPECT_EQ(bad.code, 1);
  EXPECT_TRUE(Has(bad.err, "unknown key 'duraton_s'")) << bad.err;
  EXPECT_FALSE(fs::exists(P("x.csv")));
  EXPECT_FALSE(fs::exists(P("x.truth.json")));
}

TEST_F(Cli, EveryOrbitAndFieldFlagChangesThePass) {
  // The default: SGP4 on the built-in RAX-like TLE through IGRF-14.
  const std::string base = "simulate --duration 120 --noise-nT 0 --quantization-nT 0";
  ASSERT_EQ(Run(base + " -o default.csv").code, 0);
  const std::string ref = ReadAll(P("default.csv"));
  const std::string tle = std::string(MAGCAL_TEST_DATA_DIR) + "/iss_2008.tle";
  const std::vector<std::string> variants = {
      "--field dipole",       "--field wmm",   "--circular-orbit",       "--altitude-km 700",
      "--inclination-deg 50", "--raan-deg 70", "--arg-latitude0-deg 90", "--tle '" + tle + "'",
  };
  std::vector<std::string> outputs;
  for (std::size_t i = 0; i < variants.size(); ++i) {
    const std::string out = "v" + std::to_string(i) + ".csv";
    const Result r = Run(base + " " + variants[i] + " -o " + out);
    ASSERT_EQ(r.code, 0) << variants[i] << ": " << r.err;
    outputs.push_back(ReadAll(P(out)));
    EXPECT_NE(outputs.back(), ref) << variants[i] << " did not change the pass";
  }
  // Each circular-orbit element changes the circular orbit itself.
  for (std::size_t i = 3; i <= 6; ++i) {
    EXPECT_NE(outputs[i], outputs[2]) << variants[i] << " did not change the circular orbit";
  }
  // The field model and the orbit travel through --print-config and --config.
  ASSERT_EQ(Run(base + " --field dipole --raan-deg 70 --print-config -o c.json").code, 0);
  const std::string cfg = ReadAll(P("c.json"));
  EXPECT_TRUE(Has(cfg, "\"field_model\": \"dipole\"")) << cfg;
  EXPECT_TRUE(Has(cfg, "\"raan_deg\": 70")) << cfg;
  ASSERT_EQ(Run("simulate --config c.json -o from_config.csv").code, 0);
  ASSERT_EQ(Run(base + " --field dipole --raan-deg 70 -o from_flags.csv").code, 0);
  EXPECT_EQ(ReadAll(P("from_config.csv")), ReadAll(P("from_flags.csv")));
  ASSERT_EQ(Run(base + " --tle '" + tle + "' --print-config -o t.json").code, 0);
  EXPECT_TRUE(Has(ReadAll(P("t.json")), "1 25544U")) << ReadAll(P("t.json"));
  EXPECT_FALSE(Has(ReadAll(P("t.json")), "altitude_km"));  // only the orbit in use
  ASSERT_EQ(Run("simulate --config t.json -o tle_config.csv").code, 0);
  EXPECT_EQ(ReadAll(P("tle_config.csv")), outputs[7]);
  // A circular-orbit element beside a TLE would be ignored: refused instead.
  const Result both = Run(base + " --tle '" + tle + "' --raan-deg 70 -o both.csv");
  EXPECT_EQ(both.code, 2) << both.err;
  EXPECT_FALSE(fs::exists(P("both.csv")));
  Write("both.json", ReadAll(P("t.json")).insert(1, "\"raan_deg\": 70,"));
  const Result both_json = Run("simulate --config both.json -o both.csv");
  EXPECT_EQ(both_json.code, 1);
  EXPECT_TRUE(Has(both_json.err, "raan_deg")) << both_json.err;
}

TEST_F(Cli, DemoPrintsTheTableAndWritesNothing) {
  const Result r = Run("demo");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "Resulting magnetometer accuracy")) << r.out;
  for (const char* l : {"uncalibrated", "bias ", "bias-scale", "constant", "full"}) {
    EXPECT_TRUE(Has(r.out, l)) << l;
  }
  EXPECT_TRUE(Entries().empty());
  ASSERT_EQ(Run("demo -o out").code, 0);
  EXPECT_TRUE(fs::exists(P("out/pass.csv")));
  EXPECT_NO_THROW(magcal::workflow::ReadCalibrationJson(P("out/calibration.json")));
}

TEST_F(Cli, SimulateCalibrateApplyValidateOnThreePasses) {
  // Three passes over different parts of the orbit (and of the Earth below it): each starts
  // three hours after the previous one, with its own noise.
  const char* starts[] = {"2010-12-01T00:00:00Z", "2010-12-01T03:00:00Z", "2010-12-01T06:00:00Z"};
  for (int s = 1; s <= 3; ++s) {
    const Result r = Run("simulate --seed " + std::to_string(s) + " --start " + starts[s - 1] +
                         " -o pass" + std::to_string(s) + ".csv");
    ASSERT_EQ(r.code, 0) << r.err;
  }
  {
    magcal::io::CsvReader p1(P("pass1.csv")), p2(P("pass2.csv"));
    ASSERT_TRUE(p1.Next() && p2.Next());
    const int lat = p1.RequireColumn("lat_deg");
    EXPECT_GT(std::abs(p1.Number(lat) - p2.Number(lat)), 1.0);  // not the same ground track
  }
  const Result cal = Run(
      "calibrate pass1.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT --level all -o cal.json");
  ASSERT_EQ(cal.code, 0) << cal.err;
  EXPECT_TRUE(Has(cal.out, "Resulting magnetometer accuracy")) << cal.out;
  EXPECT_TRUE(Has(cal.out, "at 20 uT")) << cal.out;
  EXPECT_TRUE(Has(cal.out, "+/-")) << cal.out;
  const magcal::workflow::CalibrationFile file =
      magcal::workflow::ReadCalibrationJson(P("cal.json"));
  ASSERT_EQ(file.levels.size(), 4u);
  EXPECT_EQ(file.Selected().level, magcal::ModelLevel::kFull);
  EXPECT_EQ(file.meta.input_sha256.size(), 64u);

  // apply streams stdin to stdout; its vectors match the simulated truth to the noise level.
  const Result ap = Run("apply cal.json", P("pass2.csv"));
  ASSERT_EQ(ap.code, 0) << ap.err;
  std::ofstream(work_ / "cal2.csv", std::ios::binary) << ap.out;
  magcal::io::CsvReader r(P("cal2.csv"));
  const int cal_x = r.RequireColumn("bx_cal_nT"), true_x = r.RequireColumn("bx_true_nT");
  const int cal_b = r.RequireColumn("b_cal_nT"), ref_b = r.RequireColumn("bref_nT");
  double sum2 = 0, sum2_mag = 0;
  std::size_t n = 0;
  while (r.Next()) {
    for (int k = 0; k < 3; ++k) {
      const double d = r.Number(cal_x + k) - r.Number(true_x + k);
      sum2 += d * d;
    }
    const double dm = r.Number(cal_b) - r.Number(ref_b);
    sum2_mag += dm * dm;
    ++n;
  }
  ASSERT_EQ(n, 9000u);
  // The simulator's per-axis noise floor: sqrt(60² + 128²/12) = 70.5 nT. The calibrated vector's
  // per-axis error is that noise through A (|A| ~ 1) plus the parameter error, small beside it.
  const double floor_nT = std::sqrt(60.0 * 60.0 + 128.0 * 128.0 / 12.0);
  const double per_axis = std::sqrt(sum2 / (3.0 * static_cast<double>(n)));
  EXPECT_LT(per_axis, 1.15 * floor_nT);
  EXPECT_GT(per_axis, 0.85 * floor_nT);
  EXPECT_LT(std::sqrt(sum2_mag / static_cast<double>(n)), 1.15 * floor_nT);

  // The cross-validation table: set 1's parameters on sets 2 and 3.
  const Result v = Run("validate cal.json pass1.csv pass2.csv pass3.csv --format csv");
  ASSERT_EQ(v.code, 0) << v.err;
  std::ofstream(work_ / "cv.csv", std::ios::binary) << v.out;
  magcal::io::CsvReader t(P("cv.csv"));
  const int before = t.RequireColumn("rmse_before_nT"),
            full = t.RequireColumn("rmse_after_full_nT");
  const int bias = t.RequireColumn("rmse_after_bias_nT");
  int rows = 0;
  while (t.Next()) {
    EXPECT_GT(t.Number(before), 1000.0);
    EXPECT_LT(t.Number(full), 1.15 * floor_nT) << t.field(0);
    EXPECT_GT(t.Number(bias), 2.0 * t.Number(full)) << t.field(0);
    ++rows;
  }
  EXPECT_EQ(rows, 3);
  const Result text = Run("validate cal.json pass1.csv pass2.csv pass3.csv");
  ASSERT_EQ(text.code, 0);
  EXPECT_TRUE(Has(text.out, "pass3.csv")) << text.out;
}

TEST_F(Cli, TelemetryInASecondFileAndUnknownReference) {
  ASSERT_EQ(Run("simulate --seed 4 --duration 1200 -o p.csv").code, 0);
  // Split: field file without currents, telemetry file with the currents at every 5th second
  // and missing the last 99 s (those samples are dropped, never extrapolated).
  magcal::io::CsvReader r(P("p.csv"));
  const int t = r.RequireColumn("unix_s");
  std::string field = "unix_s,bx_nT,by_nT,bz_nT,bref_nT\n", tel = "time,i_px,i_nx,i_py,i_ny\n";
  const int bx = r.RequireColumn("bx_nT"), ipx = r.RequireColumn("i_px_A");
  const int ref = r.RequireColumn("bref_nT");
  int i = 0;
  while (r.Next()) {
    field += std::string(r.field(t)) + "," + std::string(r.field(bx)) + "," +
             std::string(r.field(bx + 1)) + "," + std::string(r.field(bx + 2)) + "," +
             std::string(r.field(ref)) + "\n";
    if (i % 5 == 0 && i <= 1100) {
      tel += std::string(r.field(t));
      for (int k = 0; k < 4; ++k) tel += "," + std::string(r.field(ipx + k));
      tel += "\n";
    }
    ++i;
  }
  Write("f.csv", field);
  Write("t.csv", tel);
  const Result c =
      Run("calibrate f.csv --aux i_px,i_nx,i_py,i_ny --telemetry t.csv "
          "--ref-column bref_nT -o cal.json");
  ASSERT_EQ(c.code, 0) << c.err;
  EXPECT_TRUE(Has(c.err, "warning: dropped 99 samples")) << c.err;
  EXPECT_TRUE(Has(c.err, "never extrapolated")) << c.err;
  const magcal::workflow::CalibrationFile f = magcal::workflow::ReadCalibrationJson(P("cal.json"));
  EXPECT_EQ(f.Selected().num_samples, 1101);

  // Ground-style data with an unknown constant field.
  GroundCsv("g.csv");
  const Result g = Run("calibrate g.csv --ref-unknown --level bias -o g.json");
  ASSERT_EQ(g.code, 0) << g.err;
  const magcal::workflow::CalibrationFile gf = magcal::workflow::ReadCalibrationJson(P("g.json"));
  EXPECT_NEAR(gf.Selected().model.bias_nT.x(), 1500, 1.0);
  EXPECT_NEAR(gf.Selected().model.bias_nT.y(), -800, 1.0);
}

TEST_F(Cli, ReferenceFromIgrfAlongTleOrPositionColumns) {
  // A pass simulated in IGRF-14 along an SGP4 orbit (the ISS element set of 2008-09-20), then
  // calibrated with the reference magnitude computed by magcal itself: from the TLE, and from the
  // CSV's geodetic position columns. Both must reach the noise floor.
  const std::string tle = std::string(MAGCAL_TEST_DATA_DIR) + "/iss_2008.tle";
  Result r = Run("simulate --field igrf --tle '" + tle +
                 "' --start 2008-09-20T12:00:00Z --duration 6000 -o iss.csv");
  ASSERT_EQ(r.code, 0) << r.err;
  const double floor_nT = std::sqrt(60.0 * 60.0 + 128.0 * 128.0 / 12.0);
  for (const std::string& how :
       {"--tle '" + tle + "'", std::string("--position-columns lat_deg,lon_deg,alt_km")}) {
    r = Run("calibrate iss.csv --aux i_px,i_nx,i_py,i_ny --ref-model igrf " + how + " -o c.json");
    ASSERT_EQ(r.code, 0) << how << ": " << r.err;
    const magcal::workflow::CalibrationFile f = magcal::workflow::ReadCalibrationJson(P("c.json"));
    EXPECT_EQ(f.meta.reference_source, magcal::workflow::ReferenceSource::kModel);
    EXPECT_LT(f.Selected().rmse_after_nT, 1.15 * floor_nT) << how;
    EXPECT_GT(f.Selected().rmse_before_nT, 1000.0) << how;
    fs::remove(P("c.json"));
  }
  // WMM2025 does not cover 2008: refused, nothing written.
  r = Run("calibrate iss.csv --aux i_px,i_nx,i_py,i_ny --ref-model wmm -o c.json");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(Has(r.err, "validity")) << r.err;
  EXPECT_FALSE(fs::exists(P("c.json")));
}

}  // namespace

// Progress goes to stderr only, and only when asked (stderr is not a terminal here): with
// --progress a line per phase (the read with its bytes, each level's fit with its steps), none
// with --quiet or by default; the standard output is the same in all three runs.
TEST_F(Cli, ProgressIsShownOnStderrOnlyWhenAsked) {
  ASSERT_EQ(Run("simulate --seed 4 --duration 600 -o p.csv").code, 0);
  const std::string fit = "calibrate p.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT ";
  const Result plain = Run(fit + "-o cal.json");
  const Result shown = Run(fit + "--progress -o cal.json");
  const Result quiet = Run(fit + "--quiet -o cal.json");
  ASSERT_EQ(plain.code, 0) << plain.err;
  ASSERT_EQ(shown.code, 0) << shown.err;
  ASSERT_EQ(quiet.code, 0) << quiet.err;
  const std::string size = std::to_string(fs::file_size(P("p.csv")) / 1e6).substr(0, 3);
  EXPECT_TRUE(Has(shown.err, "reading p.csv: " + size)) << shown.err;
  EXPECT_TRUE(Has(shown.err, "(100%)")) << shown.err;
  EXPECT_TRUE(Has(shown.err, "done in")) << shown.err;
  EXPECT_TRUE(Has(shown.err, "fitting, level full: ")) << shown.err;
  EXPECT_TRUE(Has(shown.err, " iterations, ")) << shown.err;
  EXPECT_FALSE(Has(shown.err, "\r")) << "not a terminal: whole lines, no carriage returns";
  EXPECT_FALSE(Has(plain.err, "reading p.csv")) << plain.err;
  EXPECT_FALSE(Has(quiet.err, "reading p.csv")) << quiet.err;
  EXPECT_FALSE(Has(plain.err, "fitting")) << plain.err;
  EXPECT_EQ(shown.out, plain.out);
  EXPECT_EQ(quiet.out, plain.out);
  EXPECT_FALSE(Has(shown.out, "fitting, level"));
  EXPECT_NE(Run(fit + "--progress --quiet -o both.json").code, 0);  // they exclude each other
}

// The fit runs on every hardware thread unless told: one thread or three give the same
// calibration to its last digits (the sums are split per thread), a negative count is refused.
TEST_F(Cli, FitThreadsChangeOnlyTheLastDigits) {
  ASSERT_EQ(Run("simulate --seed 4 --duration 20000 -o p.csv").code, 0);
  const std::string fit = "calibrate p.csv --aux i_px,i_nx,i_py,i_ny --ref-column bref_nT ";
  ASSERT_EQ(Run(fit + "-o all.json").code, 0);
  ASSERT_EQ(Run(fit + "--threads 1 -o one.json").code, 0);
  ASSERT_EQ(Run(fit + "--threads 3 -o three.json").code, 0);
  const auto packed = [&](const std::string& file) {  // the model's parameters
    std::ifstream in(P(file));
    return nlohmann::json::parse(in)["levels"][0]["packed"].get<std::vector<double>>();
  };
  const std::vector<double> one = packed("one.json");
  ASSERT_EQ(one.size(), 9u + 3u * 4u);
  for (const char* other : {"all.json", "three.json"}) {
    const std::vector<double> p = packed(other);
    ASSERT_EQ(p.size(), one.size()) << other;
    for (std::size_t j = 0; j < one.size(); ++j) {
      EXPECT_NEAR(p[j], one[j], 1e-9 * std::max(1.0, std::abs(one[j]))) << other << " " << j;
    }
  }
  const Result bad = Run(fit + "--threads -1 -o bad.json");
  EXPECT_EQ(bad.code, 2);
  EXPECT_TRUE(Has(bad.err, "--threads")) << bad.err;
  EXPECT_FALSE(fs::exists(P("bad.json")));
}
