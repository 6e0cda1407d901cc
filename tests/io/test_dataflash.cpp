// The DataFlash reader against logs written here from ArduPilot's published log format (the
// LogStructure definitions: FMT type 128 describing each message, FMTU/UNIT/MULT, PARM, MSG),
// in the new layout (TimeUS, instance field, units) and the old one (TimeMS, MAG2, no units).
// The generator encodes raw integers; the reader must return them with the format's scaling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "common/log_writers.h"
#include "magcal/core/error.h"
#include "magcal/io/dataflash.h"
#include "magcal/io/flight_log.h"

namespace magcal::io {
namespace {

using Bytes = std::vector<std::uint8_t>;

using magcal::testing::DataFlashWriter;
using magcal::testing::V;

// Message definitions as ArduPilot 4.x logs them (LogStructure: name, format, labels, units,
// multipliers), plus two test types that between them use every format character.
constexpr std::uint8_t kParm = 64, kMsg = 91, kMag = 100, kBat = 101, kGps = 102, kUnit = 177,
                       kMult = 178, kFmtu = 179, kAll1 = 200, kAll2 = 201;

Bytes NewLayoutLog() {
  DataFlashWriter w;
  w.Fmt(kUnit, "UNIT", "QbZ", "TimeUS,Id,Label");
  w.Fmt(kMult, "MULT", "Qbd", "TimeUS,Id,Mult");
  w.Fmt(kFmtu, "FMTU", "QBNN", "TimeUS,FmtType,UnitIds,MultIds");
  w.Fmt(kParm, "PARM", "QNff", "TimeUS,Name,Value,Default");
  w.Fmt(kMsg, "MSG", "QZ", "TimeUS,Message");
  w.Fmt(kMag, "MAG", "QBhhhhhhhhhBI",
        "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S");
  w.Fmt(kBat, "BAT", "QBfffffcf", "TimeUS,Inst,Volt,VoltR,Curr,CurrTot,EnrgTot,Temp,Res");
  w.Fmt(kGps, "GPS", "QBBIHBcLLeffffB",
        "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U");
  w.Fmt(kAll1, "ALL1", "QbBhHiIfdnNZcC", "TimeUS,b,B,h,H,i,I2,f,d,n,N,Z,c,C");
  w.Fmt(kAll2, "ALL2", "QeELMqa", "TimeUS,e,E,L,M,q,a");
  for (auto [id, label] : std::vector<std::pair<char, const char*>>{
           {'s', "s"}, {'#', "instance"}, {'G', "Gauss"}, {'A', "A"}, {'v', "V"}, {'-', ""}}) {
    w.Message(kUnit, {0, static_cast<double>(id), std::string(label)});
  }
  for (auto [id, mult] : std::vector<std::pair<char, double>>{
           {'-', 0}, {'F', 1e-6}, {'C', 1e-3}, {'0', 1}, {'B', 1e-2}}) {
    w.Message(kMult, {0, static_cast<double>(id), mult});
  }
  w.Message(kFmtu, {0, kMag, "s#GGGGGGGGG-s", "F-CCCCCCCCC-F"});
  w.Message(kFmtu, {0, kBat, "s#vvAAA--", "F-000000-"});
  w.Message(kParm, {1000, "COMPASS_OFS_X", 12.5f, 0});
  w.Message(kParm, {1000, "COMPASS_OFS_Y", -7.0f, 0});
  w.Message(kParm, {1000, "COMPASS_DEV_ID", 97539, 0});
  w.Message(kMsg, {2000, "ArduCopter V4.5.0 (test)"});
  for (double k = 0; k < 5; ++k) {
    const double t = 10000 + 100000 * k;
    w.Message(kMag, {t, 0, 100 + k, -200, 300, 12, -7, 4, 1, 2, 3, 1, t - 50});
    w.Message(kMag, {t + 10, 1, 400 + k, 50, -60, 0, 0, 0, 0, 0, 0, 1, t});
    w.Message(kBat, {t + 20, 0, 15.9, 16.0, 2.5 + k, 100, 5, 2350, 0.01});
  }
  w.Message(kParm, {450000, "COMPASS_OFS_X", 13.0f, 0});  // changed in flight
  w.Message(kGps, {500000, 0, 3, 345600000, 2300, 12, 85, 473977420, 85455940, 48812, 0.5, 90, 0.1,
                   0, 1});
  w.Message(kAll1, {600000, -5, 250, -30000, 60000, -2000000000, 4000000000.0, 1.5, -2.25, "abcd",
                    "sixteen-chars-xx", "a long text", -12345, 54321});
  w.Message(kAll2, {600000, -123456789, 4000000000.0, -1234567890, 5, -9000000000.0, -16});
  return w.bytes();
}

double Value(const LogSeries& s, const std::string& column, std::size_t row) {
  const int c = s.Column(column);
  EXPECT_GE(c, 0) << column;
  return c < 0 ? 0.0 : s.values[c].at(row);
}

TEST(DataFlash, NewLayoutDecodedAsTheFormatSays) {
  const Bytes b = NewLayoutLog();
  EXPECT_EQ(DetectLogFormat(b), LogFormat::kDataFlash);
  const FlightLog log = ParseFlightLog(b, "new.bin");
  EXPECT_EQ(log.format, LogFormat::kDataFlash);
  EXPECT_FALSE(log.truncated);
  EXPECT_TRUE(log.warnings.empty());
  // Instances from the `I` field (MAG) and from the FMTU instance unit '#' (BAT's Inst).
  EXPECT_EQ(log.Instances("MAG"), (std::vector<int>{0, 1}));
  const LogSeries& mag0 = *log.Find("MAG", 0);
  const LogSeries& mag1 = *log.Find("MAG", 1);
  // Columns are the FMT labels less time, instance and text fields.
  EXPECT_EQ(mag0.columns, (std::vector<std::string>{"MagX", "MagY", "MagZ", "OfsX", "OfsY", "OfsZ",
                                                    "MOX", "MOY", "MOZ", "Health", "S"}));
  ASSERT_EQ(mag0.rows(), 5u);
  EXPECT_EQ(mag0.time_us[4], 410000u);
  EXPECT_EQ(Value(mag0, "MagX", 4), 104);
  EXPECT_EQ(Value(mag0, "OfsY", 0), -7);
  EXPECT_EQ(Value(mag1, "MagX", 2), 402);
  EXPECT_EQ(mag1.time_us[0], 10010u);
  EXPECT_EQ(mag0.units[0], "Gauss x 0.001");  // FMTU unit G, multiplier C = 1e-3
  EXPECT_EQ(mag0.units[mag0.Column("S")], "s x 1e-06");
  ASSERT_NE(log.Find("BAT", 0), nullptr);
  EXPECT_EQ(log.Instances("BAT"), (std::vector<int>{0}));
  const LogSeries& bat = *log.Find("BAT", 0);
  EXPECT_FLOAT_EQ(Value(bat, "Curr", 3), 5.5f);
  EXPECT_DOUBLE_EQ(Value(bat, "Temp", 0), 23.5);  // 'c': centi-degrees
  EXPECT_EQ(bat.units[bat.Column("Curr")], "A");
  const LogSeries& gps = *log.Find("GPS", 0);
  EXPECT_DOUBLE_EQ(Value(gps, "Lat", 0), 47.397742);  // 'L': 1e-7 degrees
  EXPECT_DOUBLE_EQ(Value(gps, "Lng", 0), 8.545594);
  EXPECT_DOUBLE_EQ(Value(gps, "Alt", 0), 488.12);  // 'e': centimetres -> m
  EXPECT_DOUBLE_EQ(Value(gps, "HDop", 0), 0.85);   // 'c'
  EXPECT_EQ(Value(gps, "GWk", 0), 2300);
  EXPECT_EQ(Value(gps, "GMS", 0), 345600000);
  // Every format character.
  const LogSeries& a1 = *log.Find("ALL1", 0);
  EXPECT_EQ(a1.columns,
            (std::vector<std::string>{"b", "B", "h", "H", "i", "I2", "f", "d", "c", "C"}));
  EXPECT_EQ(Value(a1, "b", 0), -5);
  EXPECT_EQ(Value(a1, "B", 0), 250);
  EXPECT_EQ(Value(a1, "h", 0), -30000);
  EXPECT_EQ(Value(a1, "H", 0), 60000);
  EXPECT_EQ(Value(a1, "i", 0), -2000000000);
  EXPECT_EQ(Value(a1, "I2", 0), 4000000000.0);
  EXPECT_EQ(Value(a1, "f", 0), 1.5);
  EXPECT_EQ(Value(a1, "d", 0), -2.25);
  EXPECT_DOUBLE_EQ(Value(a1, "c", 0), -123.45);
  EXPECT_DOUBLE_EQ(Value(a1, "C", 0), 543.21);
  const LogSeries& a2 = *log.Find("ALL2", 0);
  EXPECT_DOUBLE_EQ(Value(a2, "e", 0), -1234567.89);
  EXPECT_DOUBLE_EQ(Value(a2, "E", 0), 40000000.0);
  EXPECT_DOUBLE_EQ(Value(a2, "L", 0), -123.456789);
  EXPECT_EQ(Value(a2, "M", 0), 5);
  EXPECT_EQ(Value(a2, "q", 0), -9000000000.0);
  EXPECT_EQ(Value(a2, "a[0]", 0), -16);
  EXPECT_EQ(Value(a2, "a[31]", 0), 15);
  // Parameters at the start, the later change, and the text message.
  EXPECT_FLOAT_EQ(log.parameters.at("COMPASS_OFS_X"), 12.5f);
  EXPECT_EQ(log.parameters.at("COMPASS_DEV_ID"), 97539);
  ASSERT_EQ(log.parameter_changes.size(), 1u);
  EXPECT_EQ(log.parameter_changes[0].time_us, 450000u);
  EXPECT_EQ(log.parameter_changes[0].value, 13.0);
  ASSERT_EQ(log.messages.size(), 1u);
  EXPECT_EQ(log.messages[0].text, "ArduCopter V4.5.0 (test)");
  EXPECT_EQ(log.Find("PARM", 0), nullptr);
  EXPECT_EQ(log.Find("FMTU", 0), nullptr);
}

Bytes OldLayoutLog() {
  DataFlashWriter w;
  w.Fmt(129, "PARM", "Nf", "Name,Value");
  w.Fmt(130, "GPS", "BIHBcLLeeEefI",
        "Status,TimeMS,Week,NSats,HDop,Lat,Lng,RelAlt,Alt,Spd,GCrs,VZ,T");
  w.Fmt(131, "MAG", "Ihhhhhhhhh", "TimeMS,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOfsX,MOfsY,MOfsZ");
  w.Fmt(132, "MAG2", "Ihhhhhhhhh", "TimeMS,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOfsX,MOfsY,MOfsZ");
  w.Fmt(133, "CURR", "IhIhhhf", "TimeMS,ThrOut,ThrInt,Volt,Curr,Vcc,CurrTot");
  w.Fmt(134, "MSG", "Z", "Message");
  w.Message(129, {"COMPASS_OFS_X", -31.0f});
  w.Message(134, {"APM:Copter V3.2.1"});
  for (double k = 0; k < 4; ++k) {
    w.Message(131, {1000 + 100 * k, 120 + k, 30, -400, -31, 5, 9, 0, 0, 0});
    w.Message(132, {1005 + 100 * k, 220 + k, 35, -410, 0, 0, 0, 0, 0, 0});
    w.Message(133, {1010 + 100 * k, 300 + k, 0, 1590, 250 + 10 * k, 5000, 12.5});
  }
  w.Message(130, {3, 1500, 1800, 9, 120, -337000000, 1512000000, 1500, 4520, 25, 9000, -0.5, 0});
  return w.bytes();
}

TEST(DataFlash, OldLayoutTimeMsAndSeparateMessagesPerCompass) {
  const FlightLog log = ParseDataFlash(OldLayoutLog(), "old.bin");
  EXPECT_FALSE(log.truncated);
  const LogSeries& mag = *log.Find("MAG", 0);
  const LogSeries& mag2 = *log.Find("MAG2", 0);
  ASSERT_EQ(mag.rows(), 4u);
  EXPECT_EQ(mag.time_us, (std::vector<std::uint64_t>{1000000, 1100000, 1200000, 1300000}));
  EXPECT_EQ(Value(mag, "MagX", 3), 123);
  EXPECT_EQ(Value(mag, "OfsX", 0), -31);
  EXPECT_EQ(mag2.time_us[0], 1005000u);
  EXPECT_EQ(Value(mag2, "MagZ", 1), -410);
  EXPECT_TRUE(mag.units[0].empty());  // no FMTU in old logs
  const LogSeries& curr = *log.Find("CURR", 0);
  EXPECT_EQ(Value(curr, "Curr", 2), 270);
  const LogSeries& gps = *log.Find("GPS", 0);
  EXPECT_EQ(gps.time_us[0], 1500000u);
  EXPECT_DOUBLE_EQ(Value(gps, "Lat", 0), -33.7);
  EXPECT_DOUBLE_EQ(Value(gps, "RelAlt", 0), 15.0);
  EXPECT_DOUBLE_EQ(Value(gps, "Spd", 0), 0.25);  // 'E'
  EXPECT_FLOAT_EQ(log.parameters.at("COMPASS_OFS_X"), -31.0f);
  ASSERT_EQ(log.messages.size(), 1u);
  EXPECT_EQ(log.messages[0].text, "APM:Copter V3.2.1");
}

TEST(DataFlash, CutLastMessageToleratedAndFillIgnored) {
  const Bytes full = NewLayoutLog();
  const FlightLog whole = ParseDataFlash(full, "x");
  const std::size_t all2 = DataFlashWriter::Length("QeELMqa");
  for (std::size_t cut = 1; cut < all2; ++cut) {
    const Bytes part(full.begin(), full.end() - static_cast<std::ptrdiff_t>(cut));
    const FlightLog log = ParseDataFlash(part, "x");
    ASSERT_TRUE(log.truncated) << cut;
    EXPECT_EQ(log.truncated_at, full.size() - all2);
    EXPECT_EQ(log.Find("ALL2", 0), nullptr);
    EXPECT_EQ(log.Find("MAG", 1)->rows(), whole.Find("MAG", 1)->rows());
    ASSERT_FALSE(log.warnings.empty());
  }
  Bytes filled = full;
  filled.insert(filled.end(), 300, 0xFF);  // erased flash after the last block
  const FlightLog log = ParseDataFlash(filled, "x");
  EXPECT_FALSE(log.truncated);
  EXPECT_EQ(log.Find("ALL2", 0)->rows(), 1u);
  EXPECT_EQ(log.warnings.size(), 1u);
}

void ExpectRefusedAt(const Bytes& b, std::size_t at, const std::string& what) {
  try {
    ParseDataFlash(b, "bad.bin");
    ADD_FAILURE() << "accepted: " << what;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.bin: byte " + std::to_string(at) + ":"),
              std::string::npos)
        << what << ": " << e.what();
  }
}

TEST(DataFlash, CorruptLogRefusedWithOffset) {
  const Bytes full = OldLayoutLog();
  const std::size_t fmts = 7 * 89;  // FMT of FMT and six more
  const std::size_t parm = fmts;    // first data message
  Bytes b = full;
  b[parm] = 0x00;  // header byte
  ExpectRefusedAt(b, parm, "broken header");
  b = full;
  b[parm + 2] = 250;  // a type with no FMT
  ExpectRefusedAt(b, parm, "undefined type");
  b = full;
  b[89 + 4] = static_cast<std::uint8_t>(b[89 + 4] + 1);  // FMT length disagrees with its format
  ExpectRefusedAt(b, 89, "FMT length");
  b = full;
  b[89 + 25] = 'X';  // labels "X,me,Value": three for two format characters
  b[89 + 26] = ',';
  ExpectRefusedAt(b, 89, "label count");
  EXPECT_THROW(ParseDataFlash(Bytes{0xA3, 0x95}, "tiny"), InputError);
  EXPECT_THROW(ParseFlightLog(Bytes{'t', ',', 'x', '\n'}, "x.csv"), InputError);
}

// Crashes an audit found (each replayed by fuzz/corpus/flight_log too): two FMTs of one name with
// different columns wrote rows past the first format's column array; an FMTU whose FmtType is
// NaN indexed the 256-entry type table out of range; a UNIT / MULT id of inf was cast to char.
Bytes TwoLayoutsOfOneName() {
  DataFlashWriter w;
  w.Fmt(100, "MAG", "Qhhh", "TimeUS,MagX,MagY,MagZ");
  w.Fmt(101, "MAG", "Qhhhhhh", "TimeUS,MagX,MagY,MagZ,OfsX,OfsY,OfsZ");
  w.Message(100, {1000, 1, 2, 3});
  w.Message(101, {2000, 1, 2, 3, 4, 5, 6});
  return w.bytes();
}

TEST(DataFlash, TwoFormatsOfOneNameAreRefusedNotOverrun) {
  try {
    ParseDataFlash(TwoLayoutsOfOneName(), "two.bin");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("MAG twice with different columns"), std::string::npos)
        << e.what();
  }
  // The same name and columns under two type ids is one series (harmless).
  DataFlashWriter w;
  w.Fmt(100, "MAG", "Qhhh", "TimeUS,MagX,MagY,MagZ");
  w.Fmt(101, "MAG", "Qhhh", "TimeUS,MagX,MagY,MagZ");
  w.Message(100, {1000, 1, 2, 3});
  w.Message(101, {2000, 4, 5, 6});
  const FlightLog log = ParseDataFlash(w.bytes(), "same.bin");
  ASSERT_NE(log.Find("MAG", 0), nullptr);
  EXPECT_EQ(log.Find("MAG", 0)->rows(), 2u);
}

Bytes NonFiniteIds() {
  DataFlashWriter w;
  w.Fmt(kUnit, "UNIT", "Qff", "TimeUS,Id,Label");  // a float Id (a corrupt FMT)
  w.Fmt(kMult, "MULT", "Qfd", "TimeUS,Id,Mult");
  w.Fmt(kFmtu, "FMTU", "QfNN", "TimeUS,FmtType,UnitIds,MultIds");
  w.Fmt(kMag, "MAG", "Qhhh", "TimeUS,MagX,MagY,MagZ");
  w.Message(kUnit, {0, std::numeric_limits<double>::infinity(), 1.0});
  w.Message(kMult, {0, -std::numeric_limits<double>::infinity(), 1e-3});
  w.Message(kFmtu, {0, std::numeric_limits<double>::quiet_NaN(), "sGGG", "FCCC"});
  w.Message(kFmtu, {0, 1e30, "sGGG", "FCCC"});
  w.Message(kMag, {1000, 1, 2, 3});
  return w.bytes();
}

TEST(DataFlash, NonFiniteIdsInUnitMultAndFmtuAreIgnored) {
  const FlightLog log = ParseDataFlash(NonFiniteIds(), "ids.bin");  // no crash, no UB
  ASSERT_NE(log.Find("MAG", 0), nullptr);
  EXPECT_EQ(log.Find("MAG", 0)->rows(), 1u);
}

}  // namespace
}  // namespace magcal::io
