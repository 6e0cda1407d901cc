#include "magcal/workflow/dataset/log_dataset.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "magcal/core/attitude.h"
#include "magcal/core/error.h"
#include "magcal/io/sha256.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/units.h"
#include "magcal/workflow/dataset/attitude_reference.h"
#include "magcal/workflow/dataset/reference_model.h"

namespace magcal::workflow {
namespace {

using io::FlightLog;
using io::LogFormat;
using io::LogSeries;

constexpr double kGaussToNT = 1.0e5;
constexpr double kMilligaussToNT = 100.0;
// GPS time = UTC + 18 s since 2017-01-01; the field models do not notice a few seconds, so older
// logs (17 s and less) are not corrected further.
constexpr double kGpsEpochUnixS = 315964800.0;
constexpr double kGpsMinusUtcS = 18.0;

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

bool IsPx4(const FlightLog& log) { return log.format == LogFormat::kULog; }

/// "topic[instance]" as a user reads it.
std::string Label(const std::string& topic, int instance) {
  return topic + "[" + std::to_string(instance) + "]";
}

const LogSeries& Require(const FlightLog& log, const std::string& topic, int instance,
                         const std::string& what) {
  if (const LogSeries* s = log.Find(topic, instance)) return *s;
  std::string why = "the log has no " + Label(topic, instance) + " (" + what + ")";
  const std::vector<int> inst = log.Instances(topic);
  if (!inst.empty()) {
    why += "; instances present:";
    for (int i : inst) why += " " + std::to_string(i);
  }
  throw InputError(why + " (`magcal log FILE` lists what it holds)", log.name);
}

int RequireColumn(const LogSeries& s, const std::string& column, const std::string& log_name) {
  const int c = s.Column(column);
  if (c < 0) {
    throw InputError("no field '" + column + "' in " + Label(s.name, s.instance), log_name, 0,
                     column);
  }
  return c;
}

/// The rows of `s` whose times strictly increase (a log's topic is normally in order; a repeated
/// or backward time is dropped, as a merge by time needs).
std::vector<std::size_t> IncreasingRows(const LogSeries& s,
                                        const std::vector<bool>* keep = nullptr) {
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < s.rows(); ++r) {
    if (keep != nullptr && !(*keep)[r]) continue;
    if (!rows.empty() && s.time_us[r] <= s.time_us[rows.back()]) continue;
    rows.push_back(r);
  }
  return rows;
}

/// Columns of `s` at `rows` as a TimeSeries on the boot-time axis (s), each scaled.
io::TimeSeries ToTimeSeries(const LogSeries& s, const std::vector<std::size_t>& rows,
                            const std::vector<int>& cols, const std::vector<std::string>& names,
                            const std::vector<double>& scale) {
  io::TimeSeries ts;
  ts.source = Label(s.name, s.instance);
  ts.names = names;
  ts.values.resize(static_cast<Eigen::Index>(cols.size()), static_cast<Eigen::Index>(rows.size()));
  for (std::size_t j = 0; j < rows.size(); ++j) {
    ts.time_s.push_back(s.time_us[rows[j]] * 1e-6);
    for (std::size_t k = 0; k < cols.size(); ++k) {
      ts.values(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(j)) =
          s.values[static_cast<std::size_t>(cols[k])][rows[j]] * scale[k];
    }
  }
  return ts;
}

/// The magnetometer as read: 3×N in the log's unit, boot times, and how it was found.
struct MagTable {
  const LogSeries* series = nullptr;
  std::array<int, 3> cols{};
  std::string unit;  // "G" or "mG"
};

MagTable SelectMagnetometer(const FlightLog& log, const DatasetOptions& o);

struct MagSamples;
/// The name of field column `i` (0..2) of the magnetometer.
template <typename M>
std::string Column(const LogSeries& s, const M& m, int i) {
  return s.columns[static_cast<std::size_t>(m.table.cols[static_cast<std::size_t>(i)])];
}

MagTable SelectMagnetometer(const FlightLog& log, const DatasetOptions& o) {
  MagTable m;
  std::string topic = o.log_topic;
  if (topic.empty()) topic = IsPx4(log) ? "sensor_mag" : "MAG";
  int instance = o.log_instance;
  // Old ArduPilot logs: MAG, MAG2, MAG3 instead of the I field.
  if (!IsPx4(log) && topic == "MAG" && instance > 0 && !log.Find("MAG", instance) &&
      log.Find("MAG" + std::to_string(instance + 1), 0)) {
    topic = "MAG" + std::to_string(instance + 1);
    instance = 0;
  }
  if (IsPx4(log) && o.log_topic.empty() && log.Instances("sensor_mag").empty()) {
    const bool corrected =
        !log.Instances("vehicle_magnetometer").empty() || !log.Instances("sensor_combined").empty();
    throw InputError(std::string("the log has no raw magnetometer topic sensor_mag") +
                         (corrected ? "; vehicle_magnetometer / sensor_combined hold the field "
                                      "already corrected on board with CAL_MAG*: read one with "
                                      "--log-topic if that is what you want to fit"
                                    : ""),
                     log.name);
  }
  m.series = &Require(log, topic, instance, "the magnetometer");
  std::vector<std::string> names = o.field_columns;
  if (names.empty()) {
    if (IsPx4(log)) {
      names = m.series->Column("x") >= 0
                  ? std::vector<std::string>{"x", "y", "z"}
                  : std::vector<std::string>{"magnetometer_ga[0]", "magnetometer_ga[1]",
                                             "magnetometer_ga[2]"};
    } else {
      names = {"MagX", "MagY", "MagZ"};
    }
  }
  for (int i = 0; i < 3; ++i) m.cols[i] = RequireColumn(*m.series, names[i], log.name);
  m.unit = IsPx4(log) ? "G" : "mG";
  return m;
}

double Param(const FlightLog& log, const std::string& name, double fallback) {
  const auto it = log.parameters.find(name);
  return it == log.parameters.end() ? fallback : it->second;
}

/// ArduPilot logs MAG after correct_field(): logged = M·(s·(raw + ofs)) + motor, M the symmetric
/// matrix of COMPASS_DIA*/ODI* (identity when unset), s COMPASS_SCALE* (used in 0.8..1.3), ofs
/// the OfsX..Z and motor the MOX..Z (MOfsX..Z) of the same message. Undone per row.
Eigen::Matrix3Xd UndoArduPilot(const FlightLog& log, const MagTable& m,
                               const Eigen::Matrix3Xd& logged, std::vector<std::string>* notes) {
  const LogSeries& s = *m.series;
  const int idx = s.name == "MAG" ? s.instance : (s.name.back() - '1');
  const std::string n = idx == 0 ? "" : std::to_string(idx + 1);
  Eigen::Matrix3d mat = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d dia(Param(log, "COMPASS_DIA" + n + "_X", 0),
                            Param(log, "COMPASS_DIA" + n + "_Y", 0),
                            Param(log, "COMPASS_DIA" + n + "_Z", 0));
  if (!dia.isZero()) {
    const double ox = Param(log, "COMPASS_ODI" + n + "_X", 0);
    const double oy = Param(log, "COMPASS_ODI" + n + "_Y", 0);
    const double oz = Param(log, "COMPASS_ODI" + n + "_Z", 0);
    mat << dia.x(), ox, oy, ox, dia.y(), oz, oy, oz, dia.z();
  }
  double scale = Param(log, "COMPASS_SCALE" + n, 1.0);
  if (!(scale > 0.8 && scale < 1.3)) scale = 1.0;
  const Eigen::Matrix3d inv = mat.inverse();
  const auto col = [&](const char* a, const char* b) {
    const int c = s.Column(a);
    return c >= 0 ? c : s.Column(b);
  };
  const std::array<int, 3> ofs = {col("OfsX", "OfsX"), col("OfsY", "OfsY"), col("OfsZ", "OfsZ")};
  const std::array<int, 3> mot = {col("MOX", "MOfsX"), col("MOY", "MOfsY"), col("MOZ", "MOfsZ")};
  Eigen::Matrix3Xd raw(3, logged.cols());
  for (Eigen::Index r = 0; r < logged.cols(); ++r) {
    Eigen::Vector3d v = logged.col(r);
    Eigen::Vector3d o = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const auto row = static_cast<std::size_t>(r);
      if (mot[i] >= 0) v[i] -= s.values[static_cast<std::size_t>(mot[i])][row];
      if (ofs[i] >= 0) o[i] = s.values[static_cast<std::size_t>(ofs[i])][row];
    }
    raw.col(r) = inv * v / scale - o;
  }
  notes->push_back("ArduPilot corrections undone to get the raw field: raw = M^-1 (Mag - MO) / " +
                   Fixed(scale, 4) + " - Ofs, M from COMPASS_DIA" + n + "_*/ODI" + n + "_* (" +
                   (dia.isZero() ? "unset: identity" : "set") +
                   "); --log-as-logged keeps MAG as logged");
  return raw;
}

/// A telemetry channel: "topic.field", "topic[instance].field" or "battery_current".
struct ChannelRef {
  std::string topic;
  int instance = 0;
  std::string field;
  double scale = 1.0;
};

ChannelRef ParseChannel(const FlightLog& log, const std::string& name) {
  ChannelRef c;
  if (name == "battery_current") {
    if (IsPx4(log)) return {"battery_status", 0, "current_a", 1.0};
    if (!log.Instances("BAT").empty()) return {"BAT", 0, "Curr", 1.0};
    return {"CURR", 0, "Curr", 0.01};  // old logs: centiamperes
  }
  const auto dot = name.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == name.size()) {
    throw InputError(
        "a log's telemetry channel is topic.field or topic[instance].field (e.g. "
        "battery_status.current_a, BAT.Curr) or battery_current",
        "--aux", 0, name);
  }
  c.topic = name.substr(0, dot);
  c.field = name.substr(dot + 1);
  const auto br = c.topic.find('[');
  if (br != std::string::npos && c.topic.back() == ']') {
    try {
      c.instance = std::stoi(c.topic.substr(br + 1));
    } catch (const std::exception&) {
      throw InputError("bad instance in the channel name", "--aux", 0, name);
    }
    c.topic.resize(br);
  }
  return c;
}

/// GNSS fixes (3D only) as a TimeSeries of lat_deg, lon_deg, alt_km on the boot-time axis, and
/// the median UTC − boot offset (s) where the receiver gave UTC.
struct Gnss {
  io::TimeSeries position;
  std::optional<double> utc_minus_boot_s;
  std::string description;
};

Gnss ReadPx4Gnss(const FlightLog& log) {
  const char* topic = log.Find("vehicle_gps_position", 0) ? "vehicle_gps_position" : "sensor_gps";
  const LogSeries& s = Require(log, topic, 0, "GNSS position: vehicle_gps_position or sensor_gps");
  const bool deg = s.Column("latitude_deg") >= 0;  // newer sensor_gps
  const int lat = RequireColumn(s, deg ? "latitude_deg" : "lat", log.name);
  const int lon = RequireColumn(s, deg ? "longitude_deg" : "lon", log.name);
  int alt = s.Column(deg ? "altitude_ellipsoid_m" : "alt_ellipsoid");
  const bool ellipsoid = alt >= 0;
  if (!ellipsoid) alt = RequireColumn(s, deg ? "altitude_msl_m" : "alt", log.name);
  const int fix = s.Column("fix_type");
  const int utc = s.Column("time_utc_usec");
  std::vector<bool> keep(s.rows(), true);
  std::vector<double> offsets;
  for (std::size_t r = 0; r < s.rows(); ++r) {
    keep[r] = fix < 0 || s.values[static_cast<std::size_t>(fix)][r] >= 3;
    if (keep[r] && utc >= 0 && s.values[static_cast<std::size_t>(utc)][r] > 0) {
      offsets.push_back((s.values[static_cast<std::size_t>(utc)][r] - s.time_us[r]) * 1e-6);
    }
  }
  Gnss g;
  const double ll = deg ? 1.0 : 1e-7;
  const double hk = deg ? 1e-3 : 1e-6;  // m or mm -> km
  g.position = ToTimeSeries(s, IncreasingRows(s, &keep), {lat, lon, alt},
                            {"lat_deg", "lon_deg", "alt_km"}, {ll, ll, hk});
  if (!offsets.empty()) {
    std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
    g.utc_minus_boot_s = offsets[offsets.size() / 2];
  }
  g.description = std::string(topic) + " (lat, lon " + (deg ? "deg" : "1e-7 deg") + ", " +
                  (ellipsoid ? "height above the ellipsoid" : "altitude above mean sea level") +
                  ", UTC from time_utc_usec; 3D fixes only)";
  return g;
}

Gnss ReadArduPilotGnss(const FlightLog& log) {
  const LogSeries& s = Require(log, "GPS", 0, "GNSS position");
  const int lat = RequireColumn(s, "Lat", log.name);
  const int lon = RequireColumn(s, "Lng", log.name);
  const int alt = RequireColumn(s, "Alt", log.name);
  const int status = s.Column("Status");
  const bool old = s.Column("Week") >= 0;  // old layout: TimeMS is the GPS time of week
  const int week = RequireColumn(s, old ? "Week" : "GWk", log.name);
  const int gms = old ? -1 : RequireColumn(s, "GMS", log.name);
  const int boot_ms = old ? s.Column("T") : -1;
  LogSeries boot = s;  // the old layout's boot time is the T field (ms)
  if (old && boot_ms >= 0) {
    for (std::size_t r = 0; r < s.rows(); ++r) {
      boot.time_us[r] =
          static_cast<std::uint64_t>(s.values[static_cast<std::size_t>(boot_ms)][r]) * 1000;
    }
  }
  std::vector<bool> keep(s.rows(), true);
  std::vector<double> offsets;
  for (std::size_t r = 0; r < s.rows(); ++r) {
    keep[r] = status < 0 || s.values[static_cast<std::size_t>(status)][r] >= 3;
    const double wk = s.values[static_cast<std::size_t>(week)][r];
    const double ms = old ? s.time_us[r] / 1000.0 : s.values[static_cast<std::size_t>(gms)][r];
    if (keep[r] && wk > 0) {
      const double unix_s = kGpsEpochUnixS + wk * 604800.0 + ms * 1e-3 - kGpsMinusUtcS;
      offsets.push_back(unix_s - boot.time_us[r] * 1e-6);
    }
  }
  Gnss g;
  g.position = ToTimeSeries(boot, IncreasingRows(boot, &keep), {lat, lon, alt},
                            {"lat_deg", "lon_deg", "alt_km"}, {1.0, 1.0, 1e-3});
  if (!offsets.empty()) {
    std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
    g.utc_minus_boot_s = offsets[offsets.size() / 2];
  }
  g.description = "GPS[0] (Lat, Lng deg, Alt m above mean sea level, UTC from GWk/GMS less " +
                  Fixed(kGpsMinusUtcS, 0) + " leap s; 3D fixes only)";
  return g;
}

void RefuseCsvOnlyOptions(const DatasetOptions& o, const std::string& name) {
  auto refuse = [&](const char* flag, const char* why) {
    throw InputError(std::string(flag) + " does not apply to a flight log: " + why, name);
  };
  if (!o.telemetry_file.empty())
    refuse("--telemetry", "its telemetry is in the log (--aux topic.field)");
  if (!o.time_column.empty()) refuse("--time-column", "times are the log's timestamps");
  if (!o.position_columns.empty()) refuse("--position-columns", "positions come from its GNSS");
  if (o.reference == ReferenceSource::kColumn) refuse("--ref-column", "a log has no such column");
}

/// Merges `ts` onto `times_s`, narrowing `keep`; returns the interpolated K×N values.
Eigen::MatrixXd MergeOnto(const io::TimeSeries& ts, const Eigen::VectorXd& times_s, double max_gap,
                          std::vector<bool>& keep, std::vector<std::string>& notes,
                          const std::string& what) {
  if (ts.time_s.size() < 2) {
    throw InputError(what + " (" + ts.source + ") has fewer than two usable samples", ts.source);
  }
  io::MergeOptions mo;
  mo.max_gap_s = max_gap;
  const io::MergeResult mr = io::Interpolate(ts, times_s, mo);
  std::size_t lost = 0;
  for (std::size_t i = 0; i < keep.size(); ++i) {
    if (keep[i] && !mr.valid[i]) ++lost;
    keep[i] = keep[i] && mr.valid[i];
  }
  notes.push_back(what + ": " + ts.source + ", " + std::to_string(ts.time_s.size()) +
                  " samples merged by time" +
                  (lost ? ", " + std::to_string(lost) + " magnetometer samples outside it dropped"
                        : std::string()));
  return mr.values;
}

/// The magnetometer samples: raw field (the log's unit; ArduPilot corrections undone), boot
/// times, and the rows of the topic they came from.
struct MagSamples {
  const LogSeries* series = nullptr;
  MagTable table;
  std::vector<std::size_t> rows;
  Eigen::Matrix3Xd raw;
  Eigen::VectorXd boot_s;
  io::FieldUnit unit = io::FieldUnit::kGauss;
  double scale_to_nT = 1.0;
};

MagSamples ReadMagnetometer(const FlightLog& log, const DatasetOptions& options,
                            LoadedDataset& out) {
  MagSamples m;
  m.table = SelectMagnetometer(log, options);
  const LogSeries& s = *m.table.series;
  m.series = &s;
  m.rows = IncreasingRows(s);
  if (m.rows.size() < s.rows()) {
    out.warnings.push_back(std::to_string(s.rows() - m.rows.size()) + " samples of " +
                           Label(s.name, s.instance) + " with a repeated or earlier time dropped");
  }
  const auto n = static_cast<Eigen::Index>(m.rows.size());
  if (n == 0) throw InputError("no samples in " + Label(s.name, s.instance), log.name);
  m.unit = io::ParseFieldUnit(options.units.empty() ? m.table.unit : options.units);
  m.scale_to_nT = io::NanoteslaPerUnit(m.unit, options.counts_scale_nT);
  Eigen::Matrix3Xd logged(3, n);
  m.boot_s.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const std::size_t r = m.rows[static_cast<std::size_t>(j)];
    for (int i = 0; i < 3; ++i) {
      logged(i, j) = s.values[static_cast<std::size_t>(m.table.cols[i])][r];
    }
    m.boot_s[j] = s.time_us[r] * 1e-6;
  }
  out.notes.push_back("magnetometer: " + Label(s.name, s.instance) + " (" + Column(s, m, 0) + ", " +
                      Column(s, m, 1) + ", " + Column(s, m, 2) + ", " +
                      std::string(io::ToString(m.unit)) + "), " + std::to_string(n) + " samples, " +
                      Fixed(m.boot_s[0], 3) + " .. " + Fixed(m.boot_s[n - 1], 3) + " s since boot");
  if (IsPx4(log) && (s.name == "vehicle_magnetometer" || s.name == "sensor_combined")) {
    out.warnings.push_back(s.name +
                           " is already corrected on board with CAL_MAG*: the fit is of "
                           "what remains, not of the sensor (sensor_mag is the raw field)");
  }
  m.raw = logged;
  if (!IsPx4(log) && !options.log_as_logged && s.name.rfind("MAG", 0) == 0) {
    m.raw = UndoArduPilot(log, m.table, logged, &out.notes);
  }
  if (options.check_units) {
    std::vector<double> mag(static_cast<std::size_t>(n));
    for (Eigen::Index j = 0; j < n; ++j) mag[static_cast<std::size_t>(j)] = m.raw.col(j).norm();
    std::nth_element(mag.begin(), mag.begin() + n / 2, mag.end());
    io::CheckFieldMagnitude(mag[static_cast<std::size_t>(n / 2)], m.unit, options.counts_scale_nT,
                            log.name);
  }
  return m;
}

/// Telemetry channels, each from its topic, merged onto the magnetometer's boot times (K×N).
Eigen::MatrixXd MergeChannels(const FlightLog& log, const DatasetOptions& options,
                              const Eigen::VectorXd& boot_s, std::vector<bool>& keep,
                              LoadedDataset& out) {
  const auto K = static_cast<Eigen::Index>(options.aux_columns.size());
  Eigen::MatrixXd aux(K, boot_s.size());
  for (Eigen::Index k = 0; k < K; ++k) {
    const std::string& name = options.aux_columns[static_cast<std::size_t>(k)];
    const ChannelRef c = ParseChannel(log, name);
    const LogSeries& t = Require(log, c.topic, c.instance, "telemetry channel " + name);
    const int col = RequireColumn(t, c.field, log.name);
    const io::TimeSeries ts = ToTimeSeries(t, IncreasingRows(t), {col}, {name}, {c.scale});
    aux.row(k) =
        MergeOnto(ts, boot_s, options.max_gap_s, keep, out.notes, "channel " + name).row(0);
  }
  return aux;
}

/// The attitude quaternion (the four options.attitude_columns, "topic.field" as --aux names them,
/// e.g. PX4 vehicle_attitude.q[0..3], FRD body to NED, Hamilton, scalar first) merged onto the
/// magnetometer's boot times (4×N, file order). The series is made sign-continuous first (q and −q
/// are one rotation; a flip between two samples would interpolate through zero), then each
/// component is interpolated linearly; Attitude() normalises.
Eigen::Matrix4Xd MergeAttitude(const FlightLog& log, const DatasetOptions& options,
                               const Eigen::VectorXd& boot_s, std::vector<bool>& keep,
                               LoadedDataset& out) {
  const ChannelRef first = ParseChannel(log, options.attitude_columns[0]);
  const LogSeries& t = Require(log, first.topic, first.instance, "attitude " + first.topic);
  std::vector<int> cols;
  for (const std::string& name : options.attitude_columns) {
    const ChannelRef c = ParseChannel(log, name);
    if (c.topic != first.topic || c.instance != first.instance) {
      throw InputError("the four attitude columns must come from one topic (" +
                           Label(first.topic, first.instance) + "), not " + name,
                       "--attitude-columns", 0, name);
    }
    cols.push_back(RequireColumn(t, c.field, log.name));
  }
  io::TimeSeries ts =
      ToTimeSeries(t, IncreasingRows(t), cols, options.attitude_columns, {1.0, 1.0, 1.0, 1.0});
  for (Eigen::Index j = 0; j < ts.values.cols(); ++j) {
    const double norm = ts.values.col(j).norm();
    if (!(std::abs(norm - 1.0) < 1e-3)) {
      throw InputError("the attitude quaternion of " + ts.source + " at " +
                           Fixed(ts.time_s[static_cast<std::size_t>(j)], 3) + " s has norm " +
                           std::to_string(norm) +
                           " (a unit quaternion is expected: check "
                           "--attitude-columns)",
                       log.name);
    }
    if (j > 0 && ts.values.col(j).dot(ts.values.col(j - 1)) < 0) ts.values.col(j) *= -1.0;
  }
  const Eigen::MatrixXd q = MergeOnto(ts, boot_s, options.max_gap_s, keep, out.notes,
                                      "attitude " + Label(t.name, t.instance));
  return q;
}

/// UTC times (boot times when the log has no GNSS UTC) and, for a model, positions (3×N).
Eigen::VectorXd TimesAndPositions(const FlightLog& log, const DatasetOptions& options,
                                  const Eigen::VectorXd& boot_s, std::vector<bool>& keep,
                                  Eigen::Matrix3Xd* pos, LoadedDataset& out) {
  Eigen::VectorXd time_s = boot_s;
  const bool model = options.reference == ReferenceSource::kModel;
  if (model && !options.tle_file.empty()) {
    throw InputError("--tle with a flight log: its positions come from its GNSS (drop --tle)",
                     log.name);
  }
  if (model) {
    const Gnss g = IsPx4(log) ? ReadPx4Gnss(log) : ReadArduPilotGnss(log);
    if (!g.utc_minus_boot_s) {
      throw InputError("a field model needs the date: the log's GNSS gave no UTC time", log.name);
    }
    *pos = MergeOnto(g.position, boot_s, options.max_gap_s, keep, out.notes,
                     "position " + g.description);
    time_s.array() += *g.utc_minus_boot_s;
  } else if (IsPx4(log) || log.Find("GPS", 0)) {
    try {  // UTC if the log has it; boot time otherwise
      const Gnss g = IsPx4(log) ? ReadPx4Gnss(log) : ReadArduPilotGnss(log);
      if (g.utc_minus_boot_s) time_s.array() += *g.utc_minus_boot_s;
    } catch (const InputError&) {
    }
  }
  out.notes.push_back(time_s[0] > 1e8 ? "times: UTC from the GNSS (unix seconds)"
                                      : "times: seconds since boot (no GNSS UTC in the log)");
  return time_s;
}

/// The attitude as q_ref_from_body (read with options.attitude_convention, normalised after the
/// interpolation) and the model's field vectors in options.attitude_frame at the GNSS positions.
void LogAttitude(const DatasetOptions& options, const Eigen::Matrix4Xd& columns,
                 const Eigen::Matrix3Xd& deg_km, const Eigen::VectorXd& unix_s,
                 const std::string& source, LoadedDataset* out) {
  const AttitudeConvention conv = ParseAttitudeConvention(options.attitude_convention);
  const AttitudeFrame frame = ParseAttitudeFrame(options.attitude_frame);
  AttitudeReference& a = out->attitude;
  a.convention = ToString(conv);
  a.frame = std::string(ToString(frame));
  a.q_ref_from_body.resize(4, columns.cols());
  for (Eigen::Index i = 0; i < columns.cols(); ++i) {
    const Eigen::Quaterniond q = ReferenceFromBody(columns.col(i).normalized(), conv);
    a.q_ref_from_body.col(i) << q.w(), q.x(), q.y(), q.z();
  }
  a.b_ref_nT = ReferenceVectors(options.ref_model, TleOptions{}, PositionColumns::Kind::kGeodetic,
                                deg_km, unix_s, frame, source, &out->warnings);
}

}  // namespace

LoadedDataset LoadLogDataset(const std::string& path, const DatasetOptions& options) {
  const FlightLog log = io::ReadFlightLog(path);
  RefuseCsvOnlyOptions(options, log.name);
  LoadedDataset out;
  out.warnings = log.warnings;
  const MagSamples m = ReadMagnetometer(log, options, out);
  const LogSeries& s = *m.series;
  const auto n = static_cast<std::size_t>(m.boot_s.size());
  std::vector<bool> keep(n, true);
  const Eigen::MatrixXd aux = MergeChannels(log, options, m.boot_s, keep, out);
  const bool attitude = !options.attitude_columns.empty();
  const Eigen::Matrix4Xd att =
      attitude ? MergeAttitude(log, options, m.boot_s, keep, out) : Eigen::Matrix4Xd(4, 0);
  Eigen::Matrix3Xd pos;
  const Eigen::VectorXd time_s = TimesAndPositions(log, options, m.boot_s, keep, &pos, out);
  std::vector<Eigen::Index> idx;  // the samples every merge covers
  for (std::size_t j = 0; j < n; ++j) {
    if (keep[j]) idx.push_back(static_cast<Eigen::Index>(j));
  }
  if (idx.empty()) {
    throw InputError("no magnetometer sample lies inside the telemetry / GNSS time spans",
                     log.name);
  }
  if (idx.size() < n) {
    out.warnings.push_back("dropped " + std::to_string(n - idx.size()) + " of " +
                           std::to_string(n) +
                           " samples without telemetry or GNSS (never extrapolated)");
  }
  Dataset& d = out.data;
  d.source = log.name;
  d.raw_nT = m.raw(Eigen::all, idx) * m.scale_to_nT;
  d.time_s = time_s(idx);
  d.aux = aux(Eigen::all, idx);
  d.aux_names = options.aux_columns;
  for (auto i : idx) out.lines.push_back(m.rows[static_cast<std::size_t>(i)] + 1);
  CalibrationMetadata& meta = out.meta;
  meta.input_file = path;
  meta.log_topic = s.name;
  meta.log_instance = s.instance;
  meta.log_as_logged = options.log_as_logged && !IsPx4(log);
  if (meta.log_as_logged) {
    out.warnings.push_back(
        "MAG kept as logged (--log-as-logged): the field is already corrected on board with the "
        "COMPASS_* parameters in use, so this calibration corrects corrected data; it is "
        "recorded, and its ArduPilot export is refused (its values would be a change to the "
        "parameters in use, not absolute ones). Calibrate without --log-as-logged to export");
  }
  for (int i = 0; i < 3; ++i) {
    meta.field_columns.push_back(Label(s.name, s.instance) + "." + Column(s, m, i));
  }
  meta.field_unit = m.unit;
  meta.field_scale_to_nT = m.scale_to_nT;
  meta.reference_source = ReferenceSource::kNone;
  if (options.reference == ReferenceSource::kConstant) {
    meta.reference_source = ReferenceSource::kConstant;
    meta.reference_constant_nT = options.ref_constant_nT;
    d.ref_nT = Eigen::VectorXd::Constant(d.size(), options.ref_constant_nT);
  } else if (options.reference == ReferenceSource::kUnknownConstant) {
    meta.reference_source = ReferenceSource::kUnknownConstant;
  } else if (options.reference == ReferenceSource::kModel) {
    meta.reference_source = ReferenceSource::kModel;
    meta.reference_detail = options.ref_model + " at the log's GNSS positions";
    meta.reference_model = options.ref_model;  // reused by validate and report
    const Eigen::Matrix3Xd p = pos(Eigen::all, idx);  // lat, lon (deg), height (km)
    d.ref_nT =
        ReferenceMagnitudes(options.ref_model, TleOptions{}, PositionColumns::Kind::kGeodetic, p,
                            d.time_s, log.name, &out.warnings);
    if (attitude) LogAttitude(options, att(Eigen::all, idx), p, d.time_s, log.name, &out);
  }
  d.Validate();
  meta.channel_names = d.aux_names;
  // The logs' current channels are converted to amperes on reading (ChannelSpec scale).
  meta.channel_units.clear();
  for (const auto& name : d.aux_names) {
    const bool current =
        name == "battery_current" || name.find(".current_a") != std::string::npos ||
        name.find("BAT.Curr") != std::string::npos || name.find("CURR.Curr") != std::string::npos;
    meta.channel_units.push_back(current ? "A" : "");
  }
  if (options.compute_checksum) meta.input_sha256 = io::Sha256HexOfFile(path);
  return out;
}

std::vector<ParameterComparison> CompareWithLog(const std::string& exported_text,
                                                const io::FlightLog& log) {
  std::vector<ParameterComparison> out;
  std::istringstream in(exported_text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::string name, value;
    if (line.find('\t') != std::string::npos) {  // QGroundControl: 1 1 NAME VALUE TYPE
      std::istringstream f(line);
      std::string vehicle, component;
      f >> vehicle >> component >> name >> value;
    } else if (const auto comma = line.find(','); comma != std::string::npos) {
      name = line.substr(0, comma);
      value = line.substr(comma + 1);
    }
    if (name.empty() || value.empty()) continue;
    ParameterComparison c;
    c.name = name;
    try {
      c.exported = std::stod(value);
    } catch (const std::exception&) {
      continue;
    }
    const auto it = log.parameters.find(name);
    c.in_log = it != log.parameters.end();
    if (c.in_log) c.in_use = it->second;
    out.push_back(c);
  }
  return out;
}

int Px4CalibrationSlot(const io::FlightLog& log, const std::string& field_column) {
  const auto br = field_column.find('[');
  const auto close = field_column.find(']');
  if (br == std::string::npos || close == std::string::npos || close < br) return -1;
  int instance = 0;
  try {
    instance = std::stoi(field_column.substr(br + 1, close - br - 1));
  } catch (const std::exception&) {
    return -1;
  }
  const LogSeries* s = log.Find(field_column.substr(0, br), instance);
  if (s == nullptr || s->rows() == 0) return -1;
  const int c = s->Column("device_id");
  if (c < 0) return -1;
  const double id = s->values[static_cast<std::size_t>(c)][0];
  for (int slot = 0; slot < 4; ++slot) {
    const auto it = log.parameters.find("CAL_MAG" + std::to_string(slot) + "_ID");
    if (it != log.parameters.end() && it->second == id && id != 0) return slot;
  }
  return -1;
}

}  // namespace magcal::workflow
