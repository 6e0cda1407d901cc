// Real users' data: the right answer or a refusal with the reason, never a wrong answer. Each
// test writes a file shaped like a real one (unit suffixes, boot-relative microseconds, mA
// channels, blank cells, duplicate rows, ...) from a known truth (common/realdata_gen.h).
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "common/realdata_gen.h"
#include "common/temp_dir.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/workflow/calibrate/calibration_summary.h"
#include "magcal/workflow/calibrate/plausibility.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/export/export_calibration.h"

namespace magcal::workflow {
namespace {

using testing::Csv;
using testing::Num;
using testing::TempDir;

std::string What(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

bool Has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A drone log converted to CSV: ArduPilot-style boot microseconds, GPS position with the height
// in metres, the field in µT with bracketed units, the battery current in mA.
std::string DroneCsv(const testing::RigConfig& c, const testing::RigData& d,
                     const std::string& alt_header = "alt_m", double alt_factor = 1.0) {
  const double boot_us = 123456789.0;  // the log starts 123 s after boot
  return Csv("TimeUS,MAG_X [uT],MAG_Y [uT],MAG_Z [uT],i_bat [mA],lat_deg,lon_deg," + alt_header,
             c.samples, [&](int i) {
               return Num(boot_us + i * 1e6 / c.rate_hz) + "," + Num(d.raw_nT(0, i) / 1000) + "," +
                      Num(d.raw_nT(1, i) / 1000) + "," + Num(d.raw_nT(2, i) / 1000) + "," +
                      Num(d.current_A(0, i) * 1000) + "," + Num(c.lat_deg) + "," + Num(c.lon_deg) +
                      "," + Num(c.alt_m * alt_factor);
             });
}

DatasetOptions DroneOptions(const testing::RigConfig& c) {
  DatasetOptions o;
  o.aux_columns = {"i_bat [mA]"};
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  // Time zero of TimeUS (boot) in UTC, so that the first sample is at c.start_unix_s.
  o.time_offset = Num(c.start_unix_s - 123.456789);
  return o;
}

TEST(RealData, DroneLogWithUnitsInTheNamesGivesTheTruth) {
  const testing::RigConfig c;
  const SensorModel truth = testing::DroneTruth();
  const testing::RigData d = testing::MakeRig(c, truth);
  TempDir dir;
  const std::string p = dir.Write("drone.csv", DroneCsv(c, d));
  const LoadedDataset L = LoadDataset(p, DroneOptions(c));
  EXPECT_EQ(L.meta.field_unit, io::FieldUnit::kMicrotesla);
  EXPECT_EQ(L.meta.time_unit, "us");
  EXPECT_EQ(L.meta.position_units, "deg,m");
  ASSERT_EQ(L.meta.channel_units, (std::vector<std::string>{"mA"}));
  EXPECT_NEAR(L.data.time_s[0], c.start_unix_s, 1e-6);
  EXPECT_NEAR(L.data.ref_nT[0], d.field_nT, 1e-6);  // IGRF at 450 m, not 450 km
  FitOptions fo;
  fo.level = ModelLevel::kFull;
  const FitResult r = Calibrate(L.data, fo);
  ASSERT_TRUE(r.summary.IsUsable()) << r.summary.message;
  EXPECT_NEAR(r.model.a, truth.a, 2e-3);
  EXPECT_NEAR(r.model.b, truth.b, 2e-3);
  // S per mA is the truth's per A / 1000.
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(r.model.s_nT_per_unit(a, 0) * 1000.0, truth.s_nT_per_unit(a, 0), 2.0) << a;
  }
}

TEST(RealData, HeightInMetresReadAsKilometresIsRefused) {
  const testing::RigConfig c;
  const testing::RigData d = testing::MakeRig(c, testing::DroneTruth());
  TempDir dir;
  // The metres in a column that says km: 450 km would be an orbit, yet the drone does not move.
  const std::string km = dir.Write("km.csv", DroneCsv(c, d, "alt_km"));
  std::string w = What([&] { LoadDataset(km, DroneOptions(c)); });
  EXPECT_TRUE(Has(w, "metres read as km")) << w;
  // No unit at all: refused, asking for one.
  const std::string bare = dir.Write("bare.csv", DroneCsv(c, d, "alt"));
  w = What([&] { LoadDataset(bare, DroneOptions(c)); });
  EXPECT_TRUE(Has(w, "has no unit")) << w;
  DatasetOptions o = DroneOptions(c);
  o.position_units = "m";
  EXPECT_NEAR(LoadDataset(bare, o).data.ref_nT[0], d.field_nT, 1e-6);
  o.position_units = "ft";  // contradicts nothing, but is wrong: 450 ft is 137 m, |B| differs
  EXPECT_GT(std::abs(LoadDataset(bare, o).data.ref_nT[0] - d.field_nT), 1.0);
  // A name that says m and a flag that says km: refused.
  const std::string m = dir.Write("m.csv", DroneCsv(c, d));
  o.position_units = "km";
  w = What([&] { LoadDataset(m, o); });
  EXPECT_TRUE(Has(w, "contradictory position units")) << w;
}

TEST(RealData, RadiansAndDegE7InDegreeColumnsAreRefused) {
  testing::RigConfig c;
  c.samples = 50;
  const testing::RigData d = testing::MakeRig(c, testing::DroneTruth());
  TempDir dir;
  auto file = [&](double angle_factor) {
    return Csv("time_utc,bx_nT,by_nT,bz_nT,lat,lon,alt_m", c.samples, [&](int i) {
      return FormatIso8601Utc(d.unix_s[static_cast<std::size_t>(i)], 3) + "," +
             Num(d.raw_nT(0, i)) + "," + Num(d.raw_nT(1, i)) + "," + Num(d.raw_nT(2, i)) + "," +
             Num(c.lat_deg * angle_factor) + "," + Num(c.lon_deg * angle_factor) + ",450";
    });
  };
  DatasetOptions o;
  o.reference = ReferenceSource::kModel;
  o.ref_model = "igrf";
  const std::string rad = dir.Write("rad.csv", file(3.14159265358979323846 / 180));
  std::string w = What([&] { LoadDataset(rad, o); });
  EXPECT_TRUE(Has(w, "radians")) << w;
  o.position_units = "rad";
  EXPECT_NEAR(LoadDataset(rad, o).data.ref_nT[0], d.field_nT, 1e-3);
  o.position_units.clear();
  const std::string e7 = dir.Write("e7.csv", file(1e7));
  w = What([&] { LoadDataset(e7, o); });
  EXPECT_TRUE(Has(w, "degE7")) << w;
  o.position_units = "degE7";
  EXPECT_NEAR(LoadDataset(e7, o).data.ref_nT[0], d.field_nT, 1e-3);
}

TEST(RealData, BootRelativeTimesAreRefusedForAFieldModel) {
  testing::RigConfig c;
  c.samples = 60;
  const testing::RigData d = testing::MakeRig(c, testing::DroneTruth());
  TempDir dir;
  const std::string p = dir.Write("drone.csv", DroneCsv(c, d));
  DatasetOptions o = DroneOptions(c);
  o.time_offset.clear();
  std::string w = What([&] { LoadDataset(p, o); });
  EXPECT_TRUE(Has(w, "relative clock")) << w;
  EXPECT_TRUE(Has(w, "--time-offset")) << w;
  // Without a model the relative times are fine (e.g. a telemetry merge on the log's clock).
  DatasetOptions plain;
  plain.reference = ReferenceSource::kUnknownConstant;
  const LoadedDataset rel = LoadDataset(p, plain);
  EXPECT_NEAR(rel.data.time_s[1] - rel.data.time_s[0], 0.1, 1e-9);
  // Microseconds since 1970 in a column named "timestamp" read as seconds: year 5e7, refused
  // naming the unit; --time-units us reads them right.
  const std::string ts =
      dir.Write("ts.csv", Csv("timestamp,bx,by,bz,lat_deg,lon_deg,alt_m", 20, [&](int i) {
                  return Num((c.start_unix_s + i) * 1e6) + "," + Num(d.raw_nT(0, i)) + "," +
                         Num(d.raw_nT(1, i)) + "," + Num(d.raw_nT(2, i)) + ",47.4,8.5,450";
                }));
  DatasetOptions t;
  t.reference = ReferenceSource::kModel;
  t.ref_model = "igrf";
  w = What([&] { LoadDataset(ts, t); });
  EXPECT_TRUE(Has(w, "--time-units us")) << w;
  t.time_units = "us";
  EXPECT_NEAR(LoadDataset(ts, t).data.time_s[0], c.start_unix_s, 1e-3);
  // A name that says us and a flag that says ms: refused.
  o.time_units = "ms";
  w = What([&] { LoadDataset(p, o); });
  EXPECT_TRUE(Has(w, "contradictory time units")) << w;
}

TEST(RealData, NearlyConstantCurrentIsFlaggedAndKeptOutOfTheSelection) {
  testing::RigConfig c;
  c.current_swing_A = 0.0;  // a bench recording: the current sits at 12 A +/- 50 mA
  const SensorModel truth = testing::DroneTruth();
  const testing::RigData d = testing::MakeRig(c, truth);
  TempDir dir;
  const std::string p = dir.Write("bench.csv", DroneCsv(c, d));
  const LoadedDataset L = LoadDataset(p, DroneOptions(c));
  FitOptions fo;
  fo.level = ModelLevel::kFull;
  std::vector<FitResult> levels = CompareModelLevels(L.data, fo);
  AddPlausibilityDiagnostics(DataSpread::Of(L.data), L.meta, &levels);
  const FitResult& full = levels.back();
  ASSERT_EQ(full.level, ModelLevel::kFull);
  bool flagged = false;
  for (const auto& dg : full.diagnostics) flagged = flagged || dg.code == "weak_excitation";
  EXPECT_TRUE(flagged);
  EXPECT_EQ(full.summary.status, FitStatus::kRefused);
  const int best = SelectBestLevel(levels);
  ASSERT_GE(best, 0);
  EXPECT_EQ(levels[static_cast<std::size_t>(best)].level, ModelLevel::kConstant);
}

TEST(RealData, ScaleFarFromOneNamesTheUnit) {
  // A reference constant in µT given as if nT: every scale factor comes out near 1/1000.
  testing::RigConfig c;
  c.samples = 400;
  c.channels.clear();
  SensorModel truth = testing::DroneTruth(0);
  const testing::RigData d = testing::MakeRig(c, truth);
  TempDir dir;
  const std::string p = dir.Write("g.csv", Csv("bx_nT,by_nT,bz_nT", c.samples, [&](int i) {
                                    return Num(d.raw_nT(0, i)) + "," + Num(d.raw_nT(1, i)) + "," +
                                           Num(d.raw_nT(2, i));
                                  }));
  DatasetOptions o;
  o.reference = ReferenceSource::kConstant;
  o.ref_constant_nT = d.field_nT / 1000.0;
  EXPECT_THROW(LoadDataset(p, o), InputError);  // the reader refuses it first ...
  o.check_units = false;                        // ... and the fit's plausibility check after
  const LoadedDataset L = LoadDataset(p, o);
  FitOptions fo;
  fo.level = ModelLevel::kConstant;
  std::vector<FitResult> levels{Calibrate(L.data, fo)};
  AddPlausibilityDiagnostics(DataSpread::Of(L.data), L.meta, &levels);
  std::string msg;
  for (const auto& dg : levels[0].diagnostics) {
    if (dg.code == "implausible_scale") msg = dg.message;
  }
  EXPECT_TRUE(Has(msg, "factor of 1000")) << msg;
  EXPECT_FALSE(IsUsableFit(levels[0]));
}

// The sample arrays grow as the reader's blocks arrive, to an estimate from the bytes per row
// so far: rows that get shorter (the estimate is short, the arrays grow again) or longer (it is
// long, the arrays are cut) both give every row, in order, with its line.
TEST(RealData, ArraysGrownFromTheBlocksHoldEveryRowWhateverTheRowLengths) {
  TempDir dir;
  constexpr int kRows = 40000;  // about 5 MB: several blocks
  for (const bool shorter_later : {true, false}) {
    std::string text = "time_s,bx,by,bz,i_A,note\n";
    for (int i = 0; i < kRows; ++i) {
      const bool long_row = (i < kRows / 2) == shorter_later;
      text += std::to_string(i) + "," + std::to_string(30000 + i) + ",1000.5," +
              std::to_string(-i) + "," + std::to_string(i % 7) + "," +
              std::string(long_row ? 220 : 1, 'x') + "\n";
    }
    const std::string p = dir.Write(shorter_later ? "s.csv" : "l.csv", text);
    DatasetOptions o;
    o.aux_columns = {"i_A"};
    const LoadedDataset L = LoadDataset(p, o);
    ASSERT_EQ(L.data.size(), kRows) << shorter_later;
    ASSERT_EQ(L.lines.size(), static_cast<std::size_t>(kRows));
    for (int i = 0; i < kRows; i += 997) {
      const Eigen::Index j = i;
      EXPECT_EQ(L.data.time_s[j], i);
      EXPECT_EQ(L.data.raw_nT(0, j), 30000 + i);
      EXPECT_EQ(L.data.raw_nT(1, j), 1000.5);
      EXPECT_EQ(L.data.raw_nT(2, j), -i);
      EXPECT_EQ(L.data.aux(0, j), i % 7);
      EXPECT_EQ(L.lines[static_cast<std::size_t>(i)], static_cast<std::size_t>(i) + 2);
    }
    EXPECT_EQ(L.data.raw_nT(0, kRows - 1), 30000 + kRows - 1);
  }
}

TEST(RealData, MessyRowsBlankCellsDuplicatesAndDisorder) {
  TempDir dir;
  // The header is line 1. Line 3 has a blank cell, line 5 duplicates line 4, line 7 is out of
  // order.
  const std::string text =
      "time_s,bx,by,bz,i_bat_A\n"
      "10,30000,1000,2000,1.0\n"
      "11,30010,,2000,1.1\n"
      "12,30020,1010,2010,1.2\n"
      "12,30020,1010,2010,1.2\n"
      "14,30040,1030,2030,1.4\n"
      "13,30030,1020,2020,1.3\n";
  const std::string p = dir.Write("m.csv", text);
  DatasetOptions o;
  o.aux_columns = {"i_bat_A"};
  std::string w = What([&] { LoadDataset(p, o); });
  EXPECT_TRUE(Has(w, ":3:")) << w;
  EXPECT_TRUE(Has(w, "--skip-bad-rows")) << w;
  o.skip_bad_rows = true;
  const LoadedDataset L = LoadDataset(p, o);
  ASSERT_EQ(L.data.size(), 4);
  EXPECT_EQ(L.data.time_s[0], 10.0);
  EXPECT_EQ(L.data.time_s[2], 13.0);  // sorted
  EXPECT_EQ(L.data.time_s[3], 14.0);
  EXPECT_EQ(L.lines.ToVector(), (std::vector<std::size_t>{2, 4, 7, 6}));
  EXPECT_EQ(L.meta.skipped_lines, (std::vector<std::size_t>{3}));
  EXPECT_EQ(L.meta.duplicate_rows_dropped, 1u);
  EXPECT_TRUE(L.meta.rows_sorted);
  EXPECT_EQ(L.meta.channel_units, (std::vector<std::string>{"A"}));
  std::string all;
  for (const auto& s : L.warnings) all += s + "\n";
  EXPECT_TRUE(Has(all, "skipped 1 row")) << all;
  EXPECT_TRUE(Has(all, "duplicate")) << all;
  EXPECT_TRUE(Has(all, "sorted")) << all;
  // Two different rows at one time: refused naming both lines.
  const std::string clash =
      dir.Write("c.csv", "time_s,bx,by,bz\n10,30000,1,2\n11,30001,1,2\n11,30002,1,2\n");
  w = What([&] { LoadDataset(clash, {}); });
  EXPECT_TRUE(Has(w, "lines 3 and 4")) << w;
  // Rows alike in the field but not in a channel are different rows too.
  const std::string aux_clash = dir.Write(
      "a.csv", "time_s,bx,by,bz,i_bat_A\n10,30000,1,2,0.5\n11,30001,1,2,0.5\n11,30001,1,2,0.6\n");
  w = What([&] { LoadDataset(aux_clash, o); });
  EXPECT_TRUE(Has(w, "lines 3 and 4")) << w;
}

TEST(RealData, GroundSoftwareColumnNames) {
  TempDir dir;
  for (const std::string header : {"MAG_X [uT],MAG_Y [uT],MAG_Z [uT]",
                                   "mag_x (uT),mag_y (uT),mag_z (uT)", "MagX_uT,MagY_uT,MagZ_uT"}) {
    const std::string p = dir.Write("n.csv", header + "\n30,-20,10\n31,-19,11\n");
    const LoadedDataset L = LoadDataset(p, {});
    EXPECT_EQ(L.meta.field_unit, io::FieldUnit::kMicrotesla) << header;
    EXPECT_EQ(L.data.raw_nT(0, 0), 30000.0) << header;
  }
  // MagX without a unit is nT (the documented default).
  const std::string p = dir.Write("x.csv", "MagX,MagY,MagZ\n30000,-20000,10000\n");
  EXPECT_EQ(LoadDataset(p, {}).data.raw_nT(1, 0), -20000.0);
}

// The value of one parameter in a PX4 parameter file ("1\t1\tNAME\tVALUE\t9").
double Px4Value(const std::string& text, const std::string& name) {
  const std::size_t at = text.find("\t" + name + "\t");
  if (at == std::string::npos) return std::nan("");
  return std::stod(text.substr(at + name.size() + 2));
}

TEST(RealData, ExportsConvertTheChannelUnitToTheAutopilots) {
  // The same drone recorded with the current in mA and in A: the PX4 and ArduPilot
  // compensation must come out the same (the autopilots multiply by amperes).
  testing::RigConfig c;
  c.samples = 1200;
  const SensorModel truth = testing::DroneTruth();
  const testing::RigData d = testing::MakeRig(c, truth);
  TempDir dir;
  auto fit = [&](const std::string& header, double factor) {
    const std::string p =
        dir.Write("f.csv", Csv("time_utc,bx_nT,by_nT,bz_nT," + header, c.samples, [&](int i) {
                    return FormatIso8601Utc(d.unix_s[static_cast<std::size_t>(i)], 3) + "," +
                           Num(d.raw_nT(0, i)) + "," + Num(d.raw_nT(1, i)) + "," +
                           Num(d.raw_nT(2, i)) + "," + Num(d.current_A(0, i) * factor);
                  }));
    DatasetOptions o;
    o.aux_columns = {header};
    o.reference = ReferenceSource::kConstant;
    o.ref_constant_nT = d.field_nT;
    const LoadedDataset L = LoadDataset(p, o);
    FitOptions fo;
    fo.level = ModelLevel::kFull;
    std::vector<FitResult> levels{Calibrate(L.data, fo)};
    AddPlausibilityDiagnostics(DataSpread::Of(L.data), L.meta, &levels);
    return MakeCalibrationFile(L.meta, std::move(levels), 0);
  };
  const CalibrationFile ma = fit("i_bat [mA]", 1000.0);
  const CalibrationFile a = fit("i_bat_A", 1.0);
  ASSERT_EQ(ma.meta.channel_units, (std::vector<std::string>{"mA"}));
  ExportRequest req;
  req.format = ExportFormat::kPx4;
  req.options.compensation_channel = "i_bat [mA]";
  std::vector<std::string> warnings;
  const std::string px4_ma = ExportLevel(ma, ma.Selected(), req, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(Has(warnings[0], "converted from nT/mA to nT/A (x1000)")) << warnings[0];
  req.options.compensation_channel = "i_bat_A";
  const std::string px4_a = ExportLevel(a, a.Selected(), req, nullptr);
  for (const char* p : {"CAL_MAG0_XCOMP", "CAL_MAG0_YCOMP", "CAL_MAG0_ZCOMP"}) {
    const double v = Px4Value(px4_a, p);
    // COMP = -S (G/kA): the truth's S in nT/A times 1000/1e5.
    const int axis = p[9] - 'X';
    EXPECT_NEAR(v, -truth.s_nT_per_unit(axis, 0) * 1e-2, 5e-3) << p;  // 0.5 nT/A
    EXPECT_NEAR(Px4Value(px4_ma, p), v, 1e-6 * std::abs(v) + 1e-9) << p;
  }
  // A throttle compensation from a channel in amperes: refused.
  req.options.compensation_type = CompensationType::kThrottle;
  std::string w = What([&] { ExportLevel(a, a.Selected(), req, nullptr); });
  EXPECT_TRUE(Has(w, "throttle compensation needs a fraction")) << w;
  // A channel whose unit nobody recorded: refused, unless --comp-unit names it.
  CalibrationFile unknown = a;
  unknown.meta.channel_units = {""};
  req.options.compensation_type = CompensationType::kCurrent;
  w = What([&] { ExportLevel(unknown, unknown.Selected(), req, nullptr); });
  EXPECT_TRUE(Has(w, "does not record the unit")) << w;
  req.compensation_unit = "A";
  EXPECT_EQ(ExportLevel(unknown, unknown.Selected(), req, nullptr), px4_a);
  // The C header names each channel's unit and the rotation caveat.
  ExportRequest h;
  h.format = ExportFormat::kCHeader;
  const std::string header = ExportLevel(ma, ma.Selected(), h, nullptr);
  EXPECT_TRUE(Has(header, "u[0] = i_bat [mA] [mA]")) << header;
  EXPECT_TRUE(Has(header, "cannot see a rotation")) << header;
}

}  // namespace
}  // namespace magcal::workflow
