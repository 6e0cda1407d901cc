#include <gtest/gtest.h>

#include <cmath>

#include "magcal/core/error.h"
#include "magcal/io/columns.h"
#include "magcal/io/time_column.h"
#include "magcal/io/units.h"

namespace magcal::io {
namespace {

TEST(Units, ParseAndScale) {
  EXPECT_EQ(ParseFieldUnit("nT"), FieldUnit::kNanotesla);
  EXPECT_EQ(ParseFieldUnit("uT"), FieldUnit::kMicrotesla);
  EXPECT_EQ(ParseFieldUnit("\xc2\xb5T"), FieldUnit::kMicrotesla);  // µT
  EXPECT_EQ(ParseFieldUnit("mG"), FieldUnit::kMilligauss);
  EXPECT_EQ(ParseFieldUnit("G"), FieldUnit::kGauss);
  EXPECT_EQ(ParseFieldUnit("gauss"), FieldUnit::kGauss);
  EXPECT_EQ(ParseFieldUnit("counts"), FieldUnit::kCounts);
  EXPECT_THROW(ParseFieldUnit("tesla"), InputError);
  // 1 G = 1e-4 T = 1e5 nT; 1 mG = 100 nT; 1 µT = 1000 nT (SI definitions).
  EXPECT_EQ(NanoteslaPerUnit(FieldUnit::kGauss), 1e5);
  EXPECT_EQ(NanoteslaPerUnit(FieldUnit::kMilligauss), 100.0);
  EXPECT_EQ(NanoteslaPerUnit(FieldUnit::kMicrotesla), 1000.0);
  EXPECT_EQ(NanoteslaPerUnit(FieldUnit::kCounts, 0.25), 0.25);
}

TEST(Units, FromColumnSuffix) {
  EXPECT_EQ(UnitFromColumnName("bx_uT"), FieldUnit::kMicrotesla);
  EXPECT_EQ(UnitFromColumnName("mag_x_nT"), FieldUnit::kNanotesla);
  EXPECT_EQ(UnitFromColumnName("b_x_G"), FieldUnit::kGauss);
  EXPECT_EQ(UnitFromColumnName("bx_mG"), FieldUnit::kMilligauss);
  EXPECT_EQ(UnitFromColumnName("bx_counts"), FieldUnit::kCounts);
  EXPECT_FALSE(UnitFromColumnName("bx").has_value());
  EXPECT_FALSE(UnitFromColumnName("mag_x").has_value());
  EXPECT_EQ(StripUnitSuffix("BX_uT"), "bx");
  EXPECT_EQ(StripUnitSuffix("mag_x"), "mag_x");
}

TEST(Units, OneVocabularyForEveryColumn) {
  // Ground-software and autopilot spellings of a column's unit.
  EXPECT_EQ(UnitFromColumnName("MAG_X [uT]"), FieldUnit::kMicrotesla);
  EXPECT_EQ(UnitFromColumnName("mag_x (uT)"), FieldUnit::kMicrotesla);
  EXPECT_EQ(StripUnitSuffix("MAG_X [uT]"), "mag_x");
  EXPECT_EQ(StripUnitSuffix("mag_x (uT)"), "mag_x");
  EXPECT_EQ(StripUnitSuffix("x_km"), "x_km");  // only field units are stripped for the field
  const ColumnUnit t = SplitColumnUnit("TimeUS");
  EXPECT_EQ(t.base, "time");
  ASSERT_TRUE(t.unit.has_value());
  EXPECT_EQ(t.unit->symbol, "us");
  EXPECT_EQ(t.unit->to_base, 1e-6);
  EXPECT_EQ(SplitColumnUnit("time_usec").unit->symbol, "us");
  EXPECT_EQ(SplitColumnUnit("TimeMS").unit->to_base, 1e-3);
  EXPECT_FALSE(SplitColumnUnit("timestamp").unit.has_value());
  EXPECT_FALSE(SplitColumnUnit("bus").unit.has_value());
  const ColumnUnit alt = SplitColumnUnit("alt_ft");
  EXPECT_EQ(alt.base, "alt");
  EXPECT_EQ(alt.unit->quantity, Quantity::kLength);
  EXPECT_DOUBLE_EQ(alt.unit->to_base, 0.0003048);  // 1 ft = 0.3048 m exactly (km base)
  EXPECT_EQ(SplitColumnUnit("i_bat [mA]").unit->to_base, 1e-3);
  EXPECT_EQ(SplitColumnUnit("i_bat [mA]").base, "i_bat");
  EXPECT_EQ(SplitColumnUnit("temp (degC)").unit->quantity, Quantity::kTemperature);
  EXPECT_EQ(SplitColumnUnit("lat_degE7").unit->to_base, 1e-7);
  EXPECT_EQ(SplitColumnUnit("q_w").unit, std::nullopt);  // lower-case w is not watts
  EXPECT_EQ(SplitColumnUnit("rpm [rpm]").unit_text, "rpm");
  EXPECT_FALSE(SplitColumnUnit("rpm [rpm]").unit.has_value());
  // Channel units: from the name, or the flag; contradictions refused.
  EXPECT_EQ(ResolveChannelUnit("i_bat_mA", "", "f.csv"), "mA");
  EXPECT_EQ(ResolveChannelUnit("i_bat", "", "f.csv"), "");
  EXPECT_EQ(ResolveChannelUnit("i_bat", "amps", "f.csv"), "A");
  EXPECT_EQ(ResolveChannelUnit("thr [%]", "", "f.csv"), "%");
  EXPECT_THROW(ResolveChannelUnit("i_bat_mA", "A", "f.csv"), InputError);
  EXPECT_THROW(ResolveChannelUnit("i_bat", "furlong", "f.csv"), InputError);
  EXPECT_THROW(ParseUnit("m", Quantity::kTime, "--time-units"), InputError);
  EXPECT_EQ(ParseUnit("ms", Quantity::kTime, "--time-units").to_base, 1e-3);
}

TEST(TimeColumn, DecimalYearsSecondsAndIsoToldApart) {
  // A "date" column: 1900.0 is a year (as Unix seconds it would be 1970-01-01T00:31:40Z).
  EXPECT_EQ(DecimalYearOfCell("1900.0", DateColumnKind::kEither, "f"), 1900.0);
  EXPECT_NEAR(DecimalYearOfCell("1735689600", DateColumnKind::kEither, "f"), 2025.0, 1e-9);
  EXPECT_NEAR(DecimalYearOfCell("2025-07-02T12:00:00Z", DateColumnKind::kEither, "f"), 2025.5,
              1e-9);
  EXPECT_THROW(DecimalYearOfCell("123456", DateColumnKind::kEither, "f"), InputError);
  EXPECT_THROW(DecimalYearOfCell("1735689600", DateColumnKind::kYears, "f"), InputError);
  EXPECT_THROW(DecimalYearOfCell("2010.5", DateColumnKind::kSeconds, "f"), InputError);
  EXPECT_EQ(DateKindOfColumn("Year"), DateColumnKind::kYears);
  EXPECT_EQ(DateKindOfColumn("unix_s"), DateColumnKind::kSeconds);
  EXPECT_EQ(DateKindOfColumn("date"), DateColumnKind::kEither);
}

TEST(Units, ImplausibleMagnitudeNamesTheLikelyUnit) {
  // 0.45 read as nT is a field of 0.45 nT; as gauss it is 45000 nT, an Earth-like field.
  try {
    CheckFieldMagnitude(0.45, FieldUnit::kNanotesla, 0, "f.csv");
    FAIL();
  } catch (const InputError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("almost certainly gauss"), std::string::npos) << w;
    EXPECT_NE(w.find("--units G"), std::string::npos) << w;
  }
  try {
    CheckFieldMagnitude(45.0, FieldUnit::kNanotesla, 0, "f.csv");  // µT data read as nT
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("microtesla"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(CheckFieldMagnitude(45000.0, FieldUnit::kNanotesla, 0, "f.csv"));
  EXPECT_NO_THROW(CheckFieldMagnitude(45.0, FieldUnit::kMicrotesla, 0, "f.csv"));
  EXPECT_NO_THROW(CheckFieldMagnitude(450.0, FieldUnit::kMilligauss, 0, "f.csv"));
  EXPECT_THROW(CheckFieldMagnitude(45000.0, FieldUnit::kGauss, 0, "f.csv"), InputError);
}

TEST(Units, ImplausibleReferenceNamesTheLikelyUnit) {
  EXPECT_NO_THROW(CheckReferenceMagnitude(48500.0, "r", "fix", "f.csv"));
  EXPECT_NO_THROW(CheckReferenceMagnitude(kPlausibleMinReferenceNT, "r", "fix", "f.csv"));
  EXPECT_NO_THROW(CheckReferenceMagnitude(kPlausibleMaxReferenceNT, "r", "fix", "f.csv"));
  for (double bad : {48.5, 0.485, 4.85e6, std::nan(""), -48500.0}) {
    try {
      CheckReferenceMagnitude(bad, "the reference column 'bref'", "name it bref_uT", "f.csv");
      FAIL() << bad;
    } catch (const InputError& e) {
      const std::string w = e.what();
      EXPECT_NE(w.find("f.csv"), std::string::npos) << w;
      EXPECT_NE(w.find("'bref'"), std::string::npos) << w;
      EXPECT_NE(w.find("name it bref_uT"), std::string::npos) << w;
      if (bad == 48.5) {
        EXPECT_NE(w.find("almost certainly microtesla"), std::string::npos) << w;
      }
      if (bad == 0.485) {
        EXPECT_NE(w.find("almost certainly gauss"), std::string::npos) << w;
      }
    }
  }
}

TEST(Columns, DetectsCommonFieldNames) {
  EXPECT_EQ(FindFieldColumns({"t", "bx", "by", "bz"}, {}, "s"), (std::array<int, 3>{1, 2, 3}));
  EXPECT_EQ(FindFieldColumns({"Mag_Z", "mag_y", "MAG_X"}, {}, "s"), (std::array<int, 3>{2, 1, 0}));
  EXPECT_EQ(FindFieldColumns({"b_x_nT", "b_y_nT", "b_z_nT"}, {}, "s"),
            (std::array<int, 3>{0, 1, 2}));
  // Calibrated or truth columns are not raw field columns.
  EXPECT_THROW(FindFieldColumns({"bx_cal_nT", "by_cal_nT", "bz_cal_nT"}, {}, "s"), InputError);
  EXPECT_EQ(FindFieldColumns({"u", "v", "w"}, {"w", "v", "u"}, "s"), (std::array<int, 3>{2, 1, 0}));
  EXPECT_THROW(FindFieldColumns({"u", "v", "w"}, {"u", "v", "q"}, "s"), InputError);
  EXPECT_THROW(FindFieldColumns({"u", "v"}, {}, "s"), InputError);
}

TEST(Columns, DetectsTimeColumn) {
  EXPECT_EQ(FindTimeColumn({"time_utc", "unix_s", "bx"}, "", "s"), 1);  // numeric first
  EXPECT_EQ(FindTimeColumn({"bx", "Time"}, "", "s"), 1);
  EXPECT_EQ(FindTimeColumn({"bx"}, "", "s"), -1);
  EXPECT_THROW(FindTimeColumn({"bx"}, "when", "s"), InputError);
}

}  // namespace
}  // namespace magcal::io
