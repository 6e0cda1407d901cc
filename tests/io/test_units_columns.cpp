#include <gtest/gtest.h>

#include "magcal/core/error.h"
#include "magcal/io/columns.h"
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
