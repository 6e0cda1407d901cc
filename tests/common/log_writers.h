#pragma once
// Flight logs written byte by byte from the published formats, for the log readers' tests:
// PX4's "ULog File Format" and ArduPilot's DataFlash (FMT-described messages, LogStructure
// definitions). And two simulated calibration recordings as such logs, with a known truth.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace magcal::testing {

using Bytes = std::vector<std::uint8_t>;

/// Writes ULog: the 16-byte header, then messages (header: uint16 size, uint8 type).
class ULogWriter {
 public:
  ULogWriter() {
    const std::uint8_t magic[8] = {'U', 'L', 'o', 'g', 0x01, 0x12, 0x35, 0x01};
    bytes_.assign(magic, magic + 8);
    Put<std::uint64_t>(1000);
  }
  template <typename T>
  void Put(T v) {
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    bytes_.insert(bytes_.end(), raw, raw + sizeof(T));
  }
  void PutText(const std::string& s) { bytes_.insert(bytes_.end(), s.begin(), s.end()); }
  /// A message of `type` whose body `body()` writes.
  template <typename F>
  void Message(char type, F body) {
    const std::size_t at = bytes_.size();
    Put<std::uint16_t>(0);
    Put<std::uint8_t>(static_cast<std::uint8_t>(type));
    body();
    const auto size = static_cast<std::uint16_t>(bytes_.size() - at - 3);
    std::memcpy(&bytes_[at], &size, 2);
  }
  void Format(const std::string& text) {
    Message('F', [&] { PutText(text); });
  }
  /// 'I', 'P' (flag < 0) or 'M', 'Q' (flag = is_continued / default_types).
  void KeyValue(char type, const std::string& key, const std::string& value, int flag = -1) {
    Message(type, [&] {
      if (flag >= 0) Put<std::uint8_t>(static_cast<std::uint8_t>(flag));
      Put<std::uint8_t>(static_cast<std::uint8_t>(key.size()));
      PutText(key);
      PutText(value);
    });
  }
  void Subscribe(std::uint8_t multi_id, std::uint16_t msg_id, const std::string& topic) {
    Message('A', [&] {
      Put<std::uint8_t>(multi_id);
      Put<std::uint16_t>(msg_id);
      PutText(topic);
    });
  }
  template <typename T>
  static std::string Raw(T v) {
    std::string s(sizeof(T), '\0');
    std::memcpy(s.data(), &v, sizeof(T));
    return s;
  }
  Bytes& bytes() { return bytes_; }

 private:
  Bytes bytes_;
};

/// One DataFlash field value: a raw number (cast to the field's stored type) or text.
struct V {
  V(double r) : raw(r) {}                   // NOLINT: brace lists of numbers read best
  V(std::string t) : text(std::move(t)) {}  // NOLINT
  template <std::size_t N>
  V(const char (&t)[N]) : text(t) {}  // NOLINT
  double raw = 0.0;
  std::string text;
};

/// Writes DataFlash messages from FMT descriptions, laid out as ArduPilot's logger does.
class DataFlashWriter {
 public:
  DataFlashWriter() { Fmt(128, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"); }

  static int Size(char c) {
    switch (c) {
      case 'b':
      case 'B':
      case 'M':
        return 1;
      case 'h':
      case 'H':
      case 'c':
      case 'C':
        return 2;
      case 'i':
      case 'I':
      case 'f':
      case 'e':
      case 'E':
      case 'L':
      case 'n':
        return 4;
      case 'd':
      case 'q':
      case 'Q':
        return 8;
      case 'N':
        return 16;
      case 'a':
      case 'Z':
        return 64;
    }
    ADD_FAILURE() << "no size for " << c;
    return 0;
  }
  static int Length(const std::string& format) {
    int n = 3;
    for (char c : format) n += Size(c);
    return n;
  }
  void Fmt(std::uint8_t type, const std::string& name, const std::string& format,
           const std::string& labels) {
    formats_[type] = format;
    Write(128,
          {static_cast<double>(type), static_cast<double>(Length(format)), name, format, labels},
          "BBnNZ");
  }
  void Message(std::uint8_t type, const std::vector<V>& values) {
    Write(type, values, formats_.at(type));
  }
  Bytes& bytes() { return bytes_; }

 private:
  template <typename T>
  void Put(T v) {
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    bytes_.insert(bytes_.end(), raw, raw + sizeof(T));
  }
  void PutText(const std::string& s, int n) {
    for (int i = 0; i < n; ++i) bytes_.push_back(i < static_cast<int>(s.size()) ? s[i] : 0);
  }
  void Write(std::uint8_t type, const std::vector<V>& values, const std::string& format) {
    ASSERT_EQ(values.size(), format.size());
    bytes_.push_back(0xA3);
    bytes_.push_back(0x95);
    bytes_.push_back(type);
    for (std::size_t i = 0; i < format.size(); ++i) {
      const double r = values[i].raw;
      switch (format[i]) {
        case 'b':
          Put<std::int8_t>(static_cast<std::int8_t>(r));
          break;
        case 'B':
        case 'M':
          Put<std::uint8_t>(static_cast<std::uint8_t>(r));
          break;
        case 'h':
        case 'c':
          Put<std::int16_t>(static_cast<std::int16_t>(r));
          break;
        case 'H':
        case 'C':
          Put<std::uint16_t>(static_cast<std::uint16_t>(r));
          break;
        case 'i':
        case 'e':
        case 'L':
          Put<std::int32_t>(static_cast<std::int32_t>(r));
          break;
        case 'I':
        case 'E':
          Put<std::uint32_t>(static_cast<std::uint32_t>(r));
          break;
        case 'q':
          Put<std::int64_t>(static_cast<std::int64_t>(r));
          break;
        case 'Q':
          Put<std::uint64_t>(static_cast<std::uint64_t>(r));
          break;
        case 'f':
          Put<float>(static_cast<float>(r));
          break;
        case 'd':
          Put<double>(r);
          break;
        case 'n':
          PutText(values[i].text, 4);
          break;
        case 'N':
          PutText(values[i].text, 16);
          break;
        case 'Z':
          PutText(values[i].text, 64);
          break;
        case 'a':
          for (int k = 0; k < 32; ++k) Put<std::int16_t>(static_cast<std::int16_t>(r + k));
          break;
      }
    }
  }

  Bytes bytes_;
  std::map<std::uint8_t, std::string> formats_;
};

/// A ground rotation recording with a battery current, as a vehicle would log it: the sensor
/// reads raw = F·d_i + bias + s·I(t) (d_i unit directions on a Fibonacci sphere, F the field
/// magnitude), at 10 Hz from 1 s to 40.9 s since boot; the battery (5 Hz) and GNSS (5 Hz, fixed
/// position, UTC = utc0 + boot time) from 0.5 s to 42 s.
struct LogTruth {
  Eigen::Vector3d bias_nT{12000.0, -8000.0, 5000.0};
  Eigen::Vector3d s_nT_per_A{300.0, -150.0, 80.0};
  double lat_deg = 47.3977420, lon_deg = 8.5455940, alt_km = 0.488;
  double utc0_unix_s = 1748736000.0;  // 2025-06-01T00:00:00Z
  int samples = 400;

  static double BootS(int i) { return 1.0 + 0.1 * i; }
  static double CurrentA(double t) { return 5.0 + 4.0 * std::sin(0.3 * t); }
  Eigen::Vector3d RawNT(int i, double field_nT) const {
    const double golden = 3.14159265358979323846 * (3.0 - std::sqrt(5.0));
    const double z = 1.0 - 2.0 * (i + 0.5) / samples;
    const double r = std::sqrt(1.0 - z * z);
    const Eigen::Vector3d d(r * std::cos(golden * i), r * std::sin(golden * i), z);
    return field_nT * d + bias_nT + s_nT_per_A * CurrentA(BootS(i));
  }
};

/// The recording as a PX4 ULog: sensor_mag (gauss), battery_status, vehicle_gps_position,
/// and CAL_MAG0_* parameters "in use" (XOFF 0.1 G, ...).
inline Bytes SimulatedPx4Log(const LogTruth& truth, double field_nT) {
  ULogWriter w;
  w.Format(
      "sensor_mag:uint64_t timestamp;uint64_t timestamp_sample;uint32_t device_id;float x;"
      "float y;float z;float temperature;uint32_t error_count;bool is_external;"
      "uint8_t[7] _padding0;");
  w.Format("battery_status:uint64_t timestamp;float voltage_v;float current_a;");
  w.Format(
      "vehicle_gps_position:uint64_t timestamp;uint64_t time_utc_usec;int32_t lat;"
      "int32_t lon;int32_t alt;int32_t alt_ellipsoid;uint8_t fix_type;uint8_t[7] _padding0;");
  w.KeyValue('P', "int32_t CAL_MAG0_ID", ULogWriter::Raw<std::int32_t>(396809));
  w.KeyValue('P', "float CAL_MAG0_XOFF", ULogWriter::Raw<float>(0.1f));
  w.KeyValue('P', "float CAL_MAG0_YOFF", ULogWriter::Raw<float>(-0.05f));
  w.KeyValue('P', "float CAL_MAG0_ZOFF", ULogWriter::Raw<float>(0.02f));
  w.Subscribe(0, 0, "sensor_mag");
  w.Subscribe(0, 1, "battery_status");
  w.Subscribe(0, 2, "vehicle_gps_position");
  auto slow = [&](double t) {
    const auto us = static_cast<std::uint64_t>(std::llround(t * 1e6));
    w.Message('D', [&] {
      w.Put<std::uint16_t>(1);
      w.Put<std::uint64_t>(us);
      w.Put<float>(16.0f);
      w.Put<float>(static_cast<float>(LogTruth::CurrentA(t)));
    });
    w.Message('D', [&] {
      w.Put<std::uint16_t>(2);
      w.Put<std::uint64_t>(us);
      w.Put<std::uint64_t>(static_cast<std::uint64_t>(std::llround((truth.utc0_unix_s + t) * 1e6)));
      w.Put<std::int32_t>(static_cast<std::int32_t>(std::llround(truth.lat_deg * 1e7)));
      w.Put<std::int32_t>(static_cast<std::int32_t>(std::llround(truth.lon_deg * 1e7)));
      w.Put<std::int32_t>(static_cast<std::int32_t>(std::llround(truth.alt_km * 1e6 - 47000)));
      w.Put<std::int32_t>(static_cast<std::int32_t>(std::llround(truth.alt_km * 1e6)));
      w.Put<std::uint8_t>(3);
    });
  };
  int next = 0;
  for (double t = 0.5; t <= 42.0 + 1e-9; t += 0.2) {
    while (next < truth.samples && LogTruth::BootS(next) < t) {
      const Eigen::Vector3d g = truth.RawNT(next, field_nT) / 1e5;
      const auto us = static_cast<std::uint64_t>(std::llround(LogTruth::BootS(next) * 1e6));
      w.Message('D', [&] {
        w.Put<std::uint16_t>(0);
        w.Put<std::uint64_t>(us);
        w.Put<std::uint64_t>(us);
        w.Put<std::uint32_t>(396809);
        for (int k = 0; k < 3; ++k) w.Put<float>(static_cast<float>(g[k]));
        w.Put<float>(25.0f);
        w.Put<std::uint32_t>(0);
        w.Put<std::uint8_t>(1);  // trailing padding not logged
      });
      ++next;
    }
    slow(t);
  }
  return w.bytes();
}

/// The bias of compass `instance` in SimulatedArduPilotLog: each compass its own hard iron.
inline Eigen::Vector3d InstanceBiasNT(const LogTruth& truth, int instance) {
  return truth.bias_nT + instance * Eigen::Vector3d(3000.0, -2000.0, 1000.0);
}

/// The recording as an ArduPilot DataFlash log (4.x layout): MAG as ArduPilot logs it, after
/// adding the COMPASS_OFS_* offsets in use (-bias, rounded to mG) and a motor offset MO
/// (3, -2, 1 mG), integer milligauss; BAT; GPS with GWk/GMS; PARM COMPASS_*. With several
/// `instances`, one MAG row per compass (I = its instance, bias InstanceBiasNT) per sample, and
/// each compass's offsets in use (COMPASS_OFS_*, OFS2_*, OFS3_*).
inline Bytes SimulatedArduPilotLog(const LogTruth& truth, double field_nT,
                                   const std::vector<int>& instances = {0}) {
  DataFlashWriter w;
  w.Fmt(64, "PARM", "QNff", "TimeUS,Name,Value,Default");
  w.Fmt(100, "MAG", "QBhhhhhhhhhBI", "TimeUS,I,MagX,MagY,MagZ,OfsX,OfsY,OfsZ,MOX,MOY,MOZ,Health,S");
  w.Fmt(101, "BAT", "QBfffffcf", "TimeUS,Inst,Volt,VoltR,Curr,CurrTot,EnrgTot,Temp,Res");
  w.Fmt(102, "GPS", "QBBIHBcLLeffffB",
        "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U");
  std::vector<Eigen::Vector3d> ofs_of;
  for (int inst : instances) {
    ofs_of.push_back((-InstanceBiasNT(truth, inst) / 100.0).array().round());
    const std::string n = inst == 0 ? "" : std::to_string(inst + 1);
    w.Message(64, {0, "COMPASS_OFS" + n + "_X", ofs_of.back()[0], 0});
    w.Message(64, {0, "COMPASS_OFS" + n + "_Y", ofs_of.back()[1], 0});
    w.Message(64, {0, "COMPASS_OFS" + n + "_Z", ofs_of.back()[2], 0});
  }
  w.Message(64, {0, "COMPASS_DEV_ID", 97539, 0});
  const Eigen::Vector3d mot(3, -2, 1);
  int next = 0;
  for (double t = 0.5; t <= 42.0 + 1e-9; t += 0.2) {
    while (next < truth.samples && LogTruth::BootS(next) < t) {
      const double us = std::round(LogTruth::BootS(next) * 1e6);
      for (std::size_t j = 0; j < instances.size(); ++j) {
        const Eigen::Vector3d& ofs = ofs_of[j];
        const Eigen::Vector3d raw =
            truth.RawNT(next, field_nT) - truth.bias_nT + InstanceBiasNT(truth, instances[j]);
        const Eigen::Vector3d logged = (raw / 100.0 + ofs + mot).array().round();
        w.Message(100, {us, static_cast<double>(instances[j]), logged[0], logged[1], logged[2],
                        ofs[0], ofs[1], ofs[2], mot[0], mot[1], mot[2], 1, us});
      }
      ++next;
    }
    const double us = std::round(t * 1e6);
    w.Message(101, {us, 0, 16.0, 16.0, LogTruth::CurrentA(t), 0, 0, 2500, 0.01});
    const double gps_s = truth.utc0_unix_s + t - 315964800.0 + 18.0;
    const double week = std::floor(gps_s / 604800.0);
    w.Message(102, {us, 0, 3, std::round((gps_s - week * 604800.0) * 1000.0), week, 12, 80,
                    std::round(truth.lat_deg * 1e7), std::round(truth.lon_deg * 1e7),
                    std::round(truth.alt_km * 1e5), 0, 0, 0, 0, 1});
  }
  return w.bytes();
}

}  // namespace magcal::testing
