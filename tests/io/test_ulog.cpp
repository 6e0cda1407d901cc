// The ULog reader against three real PX4 logs (tests/io/data/logs, from PX4's pyulog project) and
// against logs built here byte by byte from the published format (nested types, padding,
// multi-instance topics, info/parameters/defaults, strings, dropouts, appended data).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "common/log_writers.h"
#include "magcal/core/error.h"
#include "magcal/io/flight_log.h"
#include "magcal/io/ulog.h"

namespace magcal::io {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::string LogPath(const std::string& file) {
  return std::string(MAGCAL_TEST_DATA_DIR) + "/logs/" + file;
}

Bytes ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::size_t Count(const FlightLog& log, const std::string& topic, int instance) {
  const LogSeries* s = log.Find(topic, instance);
  return s == nullptr ? 0 : s->rows();
}

double Value(const LogSeries& s, const std::string& column, std::size_t row) {
  const int c = s.Column(column);
  EXPECT_GE(c, 0) << column;
  return c < 0 ? 0.0 : s.values[c].at(row);
}

// The independent reading in tests/io/data/logs/README.md (PX4's pyulog test files): topic
// counts and sample.ulg's first sensor_combined row. The last rows were read separately with a
// Python struct decoder of the format (not this reader).
TEST(ULog, SampleMatchesIndependentReading) {
  const FlightLog log = ReadFlightLog(LogPath("sample.ulg"));
  EXPECT_EQ(log.format, LogFormat::kULog);
  std::set<std::string> topics;
  for (const auto& s : log.series) topics.insert(s.name);
  const std::set<std::string> expected = {"actuator_controls_0",
                                          "actuator_outputs",
                                          "commander_state",
                                          "control_state",
                                          "cpuload",
                                          "ekf2_innovations",
                                          "estimator_status",
                                          "sensor_combined",
                                          "sensor_preflight",
                                          "telemetry_status",
                                          "vehicle_attitude",
                                          "vehicle_attitude_setpoint",
                                          "vehicle_local_position",
                                          "vehicle_rates_setpoint",
                                          "vehicle_status"};
  EXPECT_EQ(topics, expected);
  const LogSeries* sc = log.Find("sensor_combined", 0);
  ASSERT_NE(sc, nullptr);
  ASSERT_EQ(sc->rows(), 17070u);
  EXPECT_EQ(sc->time_us.front(), 112614307u);
  EXPECT_EQ(Value(*sc, "magnetometer_ga[0]", 0), 0.1216617226600647);
  EXPECT_EQ(Value(*sc, "magnetometer_ga[1]", 0), 0.1450379192829132);
  EXPECT_EQ(Value(*sc, "magnetometer_ga[2]", 0), 0.44688117504119873);
  const std::size_t last = sc->rows() - 1;
  EXPECT_EQ(sc->time_us[last], 181493506u);
  EXPECT_EQ(Value(*sc, "magnetometer_ga[0]", last), 0.11607174575328827);
  EXPECT_EQ(Value(*sc, "magnetometer_ga[1]", last), 0.1463993936777115);
  EXPECT_EQ(Value(*sc, "magnetometer_ga[2]", last), 0.43165966868400574);
  EXPECT_EQ(sc->Column("timestamp"), -1);  // the time is time_us, not a column
  EXPECT_FLOAT_EQ(log.parameters.at("CAL_MAG0_XOFF"), 0.02824728563427925);
  EXPECT_EQ(log.parameters.at("CAL_MAG0_ID"), 262144);
  EXPECT_EQ(log.dropouts.size(), 4u);
  EXPECT_EQ(log.messages.size(), 4u);
  EXPECT_FALSE(log.truncated);
}

TEST(ULog, SmallLogInstancesMatchIndependentReading) {
  const FlightLog log = ReadFlightLog(LogPath("sample_log_small.ulg"));
  EXPECT_EQ(Count(log, "vehicle_magnetometer", 0), 319u);
  EXPECT_EQ(Count(log, "sensor_mag", 0), 6u);
  EXPECT_EQ(Count(log, "sensor_mag", 1), 6u);
  EXPECT_EQ(Count(log, "battery_status", 0), 21u);
  EXPECT_EQ(Count(log, "battery_status", 1), 21u);
  EXPECT_EQ(Count(log, "vehicle_gps_position", 0), 32u);
  EXPECT_EQ(log.Instances("sensor_mag"), (std::vector<int>{0, 1}));
  const LogSeries& m1 = *log.Find("sensor_mag", 1);
  EXPECT_EQ(m1.time_us.front(), 21310848u);
  EXPECT_EQ(Value(m1, "x", 0), 0.4262048900127411);
  EXPECT_EQ(Value(m1, "device_id", 0), 592905);
  EXPECT_EQ(Value(m1, "is_external", 0), 1.0);
  EXPECT_EQ(m1.time_us.back(), 26330848u);
  EXPECT_EQ(Value(m1, "z", 5), -0.053323324769735336);
  EXPECT_EQ(m1.Column("_padding0[0]"), -1);
  const LogSeries& gps = *log.Find("vehicle_gps_position", 0);
  EXPECT_EQ(Value(gps, "lat", 0), 634170622);
  EXPECT_EQ(Value(gps, "time_utc_usec", 0), 1618986658600345.0);
  EXPECT_EQ(Value(gps, "alt", 31), 62977);
  const LogSeries& bat = *log.Find("battery_status", 0);
  EXPECT_EQ(Value(bat, "current_a", 20), 0.9558941125869751);
  EXPECT_EQ(Value(bat, "voltage_cell_v[5]", 0), 3.901623010635376);
  EXPECT_FLOAT_EQ(log.parameters.at("CAL_MAG0_YOFF"), -0.2217254787683487);
  EXPECT_EQ(log.info.count("sys_name"), 1u);
}

TEST(ULog, EventsLogNestedTypesAndDefaults) {
  const FlightLog log = ReadFlightLog(LogPath("sample_px4_events.ulg"));
  EXPECT_EQ(Count(log, "vehicle_magnetometer", 0), 459u);
  EXPECT_EQ(Count(log, "sensor_mag", 0), 31u);
  EXPECT_EQ(Count(log, "battery_status", 0), 157u);
  EXPECT_EQ(Count(log, "vehicle_gps_position", 0), 583u);
  EXPECT_EQ(Count(log, "vehicle_global_position", 0), 109u);
  const LogSeries& mag = *log.Find("sensor_mag", 0);
  EXPECT_EQ(Value(mag, "x", 0), 0.21618138253688812);
  EXPECT_EQ(Value(mag, "z", 30), 0.42720621824264526);
  EXPECT_EQ(mag.time_us.back(), 1710773381218000u);
  const LogSeries& esc = *log.Find("esc_status", 0);  // esc_report[8] esc, nested
  EXPECT_EQ(Value(esc, "esc_count", 0), 6);
  EXPECT_EQ(Value(esc, "esc[0].timestamp", 0), 1710773350354000.0);
  EXPECT_FLOAT_EQ(Value(esc, "esc[1].esc_voltage", 0), 16.2f);
  EXPECT_EQ(Value(esc, "esc[1].actuator_function", 0), 102);
  EXPECT_GE(esc.Column("esc[7].esc_power"), 0);
  EXPECT_EQ(log.default_parameters.count("BAT1_N_CELLS"), 1u);  // default_types bit 0
  EXPECT_EQ(log.default_parameters.count("CAL_MAG0_ID"), 1u);
  ASSERT_EQ(log.messages.size(), 18u);
  EXPECT_EQ(log.messages[0].level, 6);
  EXPECT_EQ(log.messages[0].text, "[px4] Startup script returned successfully");
}

/// Byte offsets of the messages after the 16-byte header.
std::vector<std::size_t> MessageOffsets(const Bytes& b) {
  std::vector<std::size_t> out;
  std::size_t pos = 16;
  while (pos + 3 <= b.size()) {
    out.push_back(pos);
    pos += 3 + (b[pos] | (b[pos + 1] << 8));
  }
  return out;
}

TEST(ULog, TruncatedLogKeepsEveryWholeMessage) {
  const Bytes full = ReadBytes(LogPath("sample_log_small.ulg"));
  const FlightLog whole = ParseULog(full, "small");
  const std::vector<std::size_t> offsets = MessageOffsets(full);
  // Cut inside the last 40 messages, at every kind of place: header, size, payload.
  for (std::size_t k = offsets.size() - 40; k < offsets.size(); ++k) {
    for (std::size_t extra : {1u, 2u, 3u, 5u}) {
      const std::size_t cut = std::min(offsets[k] + extra, full.size() - 1);
      const Bytes part(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
      const FlightLog log = ParseULog(part, "small");
      ASSERT_TRUE(log.truncated) << cut;
      EXPECT_EQ(log.truncated_at, offsets[k]);
      ASSERT_FALSE(log.warnings.empty());
      // Equal to the whole log's messages before the cut.
      const Bytes clean(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(offsets[k]));
      const FlightLog ref = ParseULog(clean, "small");
      EXPECT_FALSE(ref.truncated);
      ASSERT_EQ(log.series.size(), ref.series.size());
      for (std::size_t i = 0; i < log.series.size(); ++i) {
        EXPECT_EQ(log.series[i].rows(), ref.series[i].rows());
      }
    }
  }
  EXPECT_EQ(ParseULog(full, "small").series.size(), whole.series.size());
}

TEST(ULog, CorruptLogRefusedWithOffset) {
  const Bytes full = ReadBytes(LogPath("sample_log_small.ulg"));
  const std::vector<std::size_t> offsets = MessageOffsets(full);
  auto expect_refused = [&](const Bytes& b, std::size_t at) {
    try {
      ParseULog(b, "bad.ulg");
      ADD_FAILURE() << "accepted a corrupt log (offset " << at << ")";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.ulg: byte " + std::to_string(at) + ":"),
                std::string::npos)
          << e.what();
    }
  };
  // A message type byte that is no ULog type.
  const std::size_t mid = offsets[offsets.size() / 2];
  Bytes b = full;
  b[mid + 2] = 0x07;
  expect_refused(b, mid);
  // A data message for a msg_id that was never subscribed.
  for (std::size_t off : offsets) {
    if (full[off + 2] == 'D' && off > mid) {
      b = full;
      b[off + 3] = 0xEE;
      b[off + 4] = 0xEE;
      expect_refused(b, off);
      // ... and one whose size disagrees with its format (256 bytes longer).
      b = full;
      b[off + 1] = static_cast<std::uint8_t>(b[off + 1] + 1);
      expect_refused(b, off);
      break;
    }
  }
  // Not a ULog at all.
  Bytes text = {'t', 'i', 'm', 'e', ',', 'b', 'x', '\n'};
  EXPECT_THROW(ParseULog(text, "x.csv"), InputError);
  EXPECT_THROW(ParseULog(Bytes(full.begin(), full.begin() + 10), "short"), InputError);
}

// ---- logs built from the format ----

using magcal::testing::ULogWriter;

/// A log with two instances of a topic with a nested type and padding, every info/parameter
/// kind, strings, a dropout, a sync message and an unknown message type.
Bytes SyntheticLog(bool with_flags, std::uint64_t* appended_field_offset = nullptr) {
  ULogWriter w;
  if (with_flags) {
    w.Message('B', [&] {
      for (int i = 0; i < 8; ++i) w.Put<std::uint8_t>(0);
      w.Put<std::uint8_t>(appended_field_offset != nullptr ? 1 : 0);
      for (int i = 0; i < 7; ++i) w.Put<std::uint8_t>(0);
      if (appended_field_offset != nullptr) *appended_field_offset = w.bytes().size();
      for (int i = 0; i < 3; ++i) w.Put<std::uint64_t>(0);
    });
  }
  w.Format("vec3:float x;float y;float z;uint8_t[4] _padding0;");
  w.Format(
      "probe:uint64_t timestamp;vec3[2] v;int16_t count;bool ok;char[3] tag;uint8_t[3] _padding0;");
  w.KeyValue('I', "char[7] sys_name", "TestFMU");
  w.KeyValue('I', "int32_t ver_sw_release", ULogWriter::Raw<std::int32_t>(42));
  w.KeyValue('M', "char[10] perf", "first ", 0);
  w.KeyValue('M', "char[10] perf", "second", 1);
  w.KeyValue('P', "float CAL_MAG0_XOFF", ULogWriter::Raw<float>(0.25f));
  w.KeyValue('P', "int32_t CAL_MAG0_ID", ULogWriter::Raw<std::int32_t>(1234));
  w.KeyValue('Q', "float CAL_MAG0_XOFF", ULogWriter::Raw<float>(0.0f), 1);
  w.KeyValue('Q', "float CAL_MAG0_YOFF", ULogWriter::Raw<float>(9.0f), 2);  // config only
  auto subscribe = [&](std::uint8_t multi_id, std::uint16_t msg_id) {
    w.Message('A', [&] {
      w.Put<std::uint8_t>(multi_id);
      w.Put<std::uint16_t>(msg_id);
      w.PutText("probe");
    });
  };
  auto data = [&](std::uint16_t msg_id, std::uint64_t t, float base) {
    w.Message('D', [&] {
      w.Put<std::uint16_t>(msg_id);
      w.Put<std::uint64_t>(t);
      for (int k = 0; k < 2; ++k) {
        w.Put<float>(base + 3 * k);
        w.Put<float>(base + 3 * k + 1);
        w.Put<float>(base + 3 * k + 2);
        w.Put<std::uint32_t>(0xDEADBEEF);  // nested padding: present, ignored
      }
      w.Put<std::int16_t>(static_cast<std::int16_t>(-t));
      w.Put<std::uint8_t>(1);
      w.PutText("abc");  // trailing _padding0[3] not logged
    });
  };
  subscribe(0, 7);
  subscribe(1, 9);
  data(7, 100, 1.0f);
  data(9, 150, 10.0f);
  w.Message('L', [&] {
    w.Put<std::uint8_t>('3');
    w.Put<std::uint64_t>(160);
    w.PutText("mag error");
  });
  w.Message('C', [&] {
    w.Put<std::uint8_t>('6');
    w.Put<std::uint16_t>(5);
    w.Put<std::uint64_t>(170);
    w.PutText("tagged");
  });
  w.Message('O', [&] { w.Put<std::uint16_t>(25); });
  w.Message('S', [&] {
    for (std::uint8_t c : {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12}) w.Put<std::uint8_t>(c);
  });
  w.Message('X', [&] { w.PutText("from a newer logger"); });
  w.KeyValue('P', "float CAL_MAG0_XOFF", ULogWriter::Raw<float>(0.5f));  // changed in flight
  data(7, 200, 2.0f);
  w.Message('R', [&] { w.Put<std::uint16_t>(9); });
  return w.bytes();
}

TEST(ULog, SyntheticLogEveryMessageKind) {
  for (bool flags : {false, true}) {
    const FlightLog log = ParseULog(SyntheticLog(flags), "synthetic");
    ASSERT_EQ(log.series.size(), 2u);
    const LogSeries& a = *log.Find("probe", 0);
    const LogSeries& b = *log.Find("probe", 1);
    EXPECT_EQ(a.columns, (std::vector<std::string>{"v[0].x", "v[0].y", "v[0].z", "v[1].x", "v[1].y",
                                                   "v[1].z", "count", "ok"}));
    EXPECT_EQ(a.time_us, (std::vector<std::uint64_t>{100, 200}));
    EXPECT_EQ(Value(a, "v[1].z", 1), 7.0);  // base 2 + 3 + 2
    EXPECT_EQ(Value(a, "count", 0), -100);
    EXPECT_EQ(Value(a, "ok", 0), 1.0);
    EXPECT_EQ(b.time_us, (std::vector<std::uint64_t>{150}));
    EXPECT_EQ(Value(b, "v[0].x", 0), 10.0);
    EXPECT_EQ(log.info.at("sys_name"), "TestFMU");
    EXPECT_EQ(std::stod(log.info.at("ver_sw_release")), 42);
    EXPECT_EQ(log.info.at("perf"), "first second");
    EXPECT_EQ(log.parameters.at("CAL_MAG0_XOFF"), 0.25);
    EXPECT_EQ(log.parameters.at("CAL_MAG0_ID"), 1234);
    ASSERT_EQ(log.parameter_changes.size(), 1u);
    EXPECT_EQ(log.parameter_changes[0].value, 0.5);
    EXPECT_EQ(log.parameter_changes[0].time_us, 150u);
    EXPECT_EQ(log.default_parameters.at("CAL_MAG0_XOFF"), 0.0);
    EXPECT_EQ(log.default_parameters.count("CAL_MAG0_YOFF"), 0u);
    ASSERT_EQ(log.messages.size(), 2u);
    EXPECT_EQ(log.messages[0].level, 3);
    EXPECT_EQ(log.messages[0].text, "mag error");
    EXPECT_EQ(log.messages[1].time_us, 170u);
    ASSERT_EQ(log.dropouts.size(), 1u);
    EXPECT_EQ(log.dropouts[0].duration_ms, 25u);
    ASSERT_EQ(log.warnings.size(), 1u);  // the unknown 'X' message
    EXPECT_NE(log.warnings[0].find("X"), std::string::npos);
  }
}

TEST(ULog, AppendedDataAfterACutMessage) {
  std::uint64_t field = 0;
  Bytes b = SyntheticLog(true, &field);
  // Cut the log inside its last message, as a crash would, then append a data message.
  const std::vector<std::size_t> offsets = MessageOffsets(b);
  b.resize(offsets.back() + 2);
  const std::uint64_t appended_at = b.size();
  std::memcpy(&b[field], &appended_at, 8);
  ULogWriter tail;
  tail.bytes().clear();
  tail.Message('D', [&] {
    tail.Put<std::uint16_t>(7);
    tail.Put<std::uint64_t>(300);
    for (int i = 0; i < 8; ++i) tail.Put<float>(0.0f);
    tail.Put<std::int16_t>(3);
    tail.Put<std::uint8_t>(0);
    tail.PutText("xyz");
  });
  b.insert(b.end(), tail.bytes().begin(), tail.bytes().end());
  const FlightLog log = ParseULog(b, "appended");
  EXPECT_FALSE(log.truncated);
  const LogSeries& a = *log.Find("probe", 0);
  EXPECT_EQ(a.time_us, (std::vector<std::uint64_t>{100, 200, 300}));
  EXPECT_EQ(Value(a, "count", 2), 3);
  bool warned = false;
  for (const auto& w : log.warnings) warned |= w.find("appended data") != std::string::npos;
  EXPECT_TRUE(warned);
  // An appended-data offset past the end of the file is refused.
  const std::uint64_t bad = b.size() + 10;
  std::memcpy(&b[field], &bad, 8);
  EXPECT_THROW(ParseULog(b, "appended"), InputError);
}

TEST(ULog, MalformedDefinitionsRefused) {
  auto log_with = [](const std::string& format, const std::string& topic) {
    ULogWriter w;
    w.Format(format);
    w.Message('A', [&] {
      w.Put<std::uint8_t>(0);
      w.Put<std::uint16_t>(1);
      w.PutText(topic);
    });
    return w.bytes();
  };
  EXPECT_NO_THROW(ParseULog(log_with("t:uint64_t timestamp;float x;", "t"), "ok"));
  EXPECT_THROW(ParseULog(log_with("t:uint64_t timestamp;float x;", "u"), "no format"), InputError);
  EXPECT_THROW(ParseULog(log_with("t:uint64_t timestamp;nothing x;", "t"), "bad type"), InputError);
  EXPECT_THROW(ParseULog(log_with("t:uint64_t timestamp;t inner;", "t"), "cycle"), InputError);
  EXPECT_THROW(ParseULog(log_with("t:float[x] x;", "t"), "bad count"), InputError);
  EXPECT_THROW(ParseULog(log_with("t:uint8_t[65535] a;uint8_t[9] b;", "t"), "too big"), InputError);
  EXPECT_THROW(ParseULog(log_with("no colon", "t"), "no name"), InputError);
}

TEST(ULog, DetectedByContentWhateverTheName) {
  const Bytes full = ReadBytes(LogPath("sample_log_small.ulg"));
  EXPECT_EQ(DetectLogFormat(full), LogFormat::kULog);
  EXPECT_EQ(DetectLogFile(LogPath("sample_log_small.ulg")), LogFormat::kULog);
  EXPECT_EQ(DetectLogFile(LogPath("README.md")), LogFormat::kUnknown);
  EXPECT_EQ(DetectLogFile("-"), LogFormat::kUnknown);
  EXPECT_EQ(DetectLogFormat(Bytes{'U', 'L', 'o', 'g', 0x01, 0x12}), LogFormat::kUnknown);
}

}  // namespace
}  // namespace magcal::io
