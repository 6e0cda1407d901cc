#include "magcal/realtime/export.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/realtime/corrector.h"

namespace magcal {
namespace {

constexpr double kNanoteslaPerGauss = 1e5;
constexpr double kNanoteslaPerMilligauss = 100.0;

// Shortest text that reads back as the same double (tries 15, 16, then 17 digits).
std::string Exact(double v) {
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  std::string s = buf;
  // A C double literal needs a '.' or an exponent to be read as floating point in every context.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

// Single-precision parameter value (the autopilots store float32): 9 significant digits.
std::string Float32Text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(static_cast<float>(v)));
  return buf;
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

bool IsCIdentifier(const std::string& s) {
  if (s.empty()) return false;
  auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (!alpha(s[0])) return false;
  for (char c : s) {
    if (!alpha(c) && !(c >= '0' && c <= '9')) return false;
  }
  return true;
}

// Text safe inside a C string literal and inside a C comment.
std::string CString(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += '?';
    } else {
      out += c;
    }
  }
  return out;
}
std::string CommentSafe(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '*' && i + 1 < s.size() && s[i + 1] == '/') {
      out += "* /";
      ++i;
    } else if (s[i] == '\n' || s[i] == '\r') {
      out += ' ';
    } else {
      out += s[i];
    }
  }
  return out;
}

std::vector<std::string> NamesOrDefault(const SensorModel& model,
                                        const std::vector<std::string>& names) {
  if (!names.empty()) {
    if (static_cast<int>(names.size()) != model.num_channels()) {
      throw InputError("the calibration has " + std::to_string(model.num_channels()) +
                       " telemetry channels but " + std::to_string(names.size()) +
                       " channel names were given");
    }
    return names;
  }
  std::vector<std::string> out;
  for (int k = 0; k < model.num_channels(); ++k) {
    std::string name = "u";
    name.append(std::to_string(k));
    out.push_back(std::move(name));
  }
  return out;
}

std::string UnitOrUnknown(const ExportOptions& o, int k) {
  const auto i = static_cast<std::size_t>(k);
  return i < o.channel_units.size() && !o.channel_units[i].empty() ? o.channel_units[i]
                                                                   : std::string("unit unknown");
}

std::string NotesComment(const ExportOptions& o) {
  std::string s;
  for (const auto& n : o.notes) s += "# NOTE: " + CommentSafe(n) + "\n";
  return s;
}

void CheckModelAndOptions(const SensorModel& model, const ExportOptions& options) {
  std::string why;
  if (!model.IsValid(&why)) throw InputError("cannot export the calibration: " + why);
  if (!options.IsValid(&why)) throw InputError("export options: " + why);
}

// What an autopilot's form keeps and drops, shared by PX4 and ArduPilot.
struct AutopilotForm {
  Eigen::Vector3d bias_nT;
  SymmetricPolarForm polar;
  int comp_channel = -1;             // index into the model's channels, or -1
  std::vector<std::string> dropped;  // channel names whose S is not exported
  std::vector<double> dropped_norm;  // |S column| (nT/unit)
};

AutopilotForm MakeAutopilotForm(const SensorModel& model, const std::vector<std::string>& names,
                                const ExportOptions& options) {
  AutopilotForm f;
  f.bias_nT = model.bias_nT;
  f.polar = SymmetricPolarFactor(model.Correction());
  if (!options.compensation_channel.empty()) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      if (names[k] == options.compensation_channel) f.comp_channel = static_cast<int>(k);
    }
    if (f.comp_channel < 0) {
      std::string list;
      for (const auto& n : names) {
        if (!list.empty()) list.append(", ");
        list.append(n);
      }
      throw InputError("compensation channel '" + options.compensation_channel +
                       "' is not in the calibration (its channels: " +
                       (list.empty() ? std::string("none") : list) + ")");
    }
  }
  for (int k = 0; k < model.num_channels(); ++k) {
    if (k == f.comp_channel) continue;
    f.dropped.push_back(names[static_cast<std::size_t>(k)]);
    f.dropped_norm.push_back(model.s_nT_per_unit.col(k).norm());
  }
  return f;
}

// Comment lines (prefix "# ") saying what the form cannot carry.
std::string LimitsComment(const AutopilotForm& f, const std::string& autopilot) {
  std::ostringstream os;
  os << "# NOT CARRIED by the " << autopilot << " form:\n";
  os << "#  - the rotation-free lower-triangular matrix A = T^-1: " << autopilot
     << " applies a symmetric matrix. Exported is\n"
        "#    the symmetric polar factor P = (A^T A)^(1/2) = U^T A (A = U P, U a rotation): "
        "every field magnitude is\n"
        "#    corrected exactly as by A; corrected vectors are those of magcal rotated by U^T, "
        "a rotation of "
     << Fixed(f.polar.rotation_angle_rad * kDegPerRad, 4)
     << " deg,\n"
        "#    which attitude-independent calibration cannot observe (align the frame with "
        "attitude data if it matters).\n";
  if (f.dropped.empty()) {
    os << "#  - nothing else: every telemetry channel of the calibration is carried.\n";
  } else {
    os << "#  - the time-varying bias of " << f.dropped.size()
       << " telemetry channel(s); their effect stays in the corrected field:\n";
    for (std::size_t i = 0; i < f.dropped.size(); ++i) {
      os << "#      " << f.dropped[i] << ": |S column| = " << Fixed(f.dropped_norm[i], 1)
         << " nT per channel unit\n";
    }
    os << "#    (" << autopilot
       << " compensates one quantity, throttle or battery current; choose one channel with "
          "--comp-channel).\n";
  }
  os << "#  - double precision: " << autopilot
     << " stores parameters as 32-bit floats (about 7 significant digits).\n";
  return os.str();
}

}  // namespace

std::string_view ToString(ExportFormat format) {
  switch (format) {
    case ExportFormat::kJson:
      return "json";
    case ExportFormat::kCHeader:
      return "c-header";
    case ExportFormat::kPx4:
      return "px4";
    case ExportFormat::kArduPilot:
      return "ardupilot";
  }
  return "unknown";
}

ExportFormat ParseExportFormat(std::string_view name) {
  for (ExportFormat f : {ExportFormat::kJson, ExportFormat::kCHeader, ExportFormat::kPx4,
                         ExportFormat::kArduPilot}) {
    if (name == ToString(f)) return f;
  }
  throw InputError("unknown export format '" + std::string(name) +
                       "'; expected json, c-header, px4 or ardupilot",
                   "--format");
}

std::string_view ToString(CompensationType type) {
  return type == CompensationType::kThrottle ? "throttle" : "current";
}

CompensationType ParseCompensationType(std::string_view name) {
  if (name == "throttle") return CompensationType::kThrottle;
  if (name == "current") return CompensationType::kCurrent;
  throw InputError(
      "unknown compensation type '" + std::string(name) + "'; expected throttle or current",
      "--comp-type");
}

bool ExportOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (!IsCIdentifier(symbol_prefix)) {
    return fail("symbol prefix '" + symbol_prefix + "' is not a C identifier");
  }
  if (instance < 0 || instance > 3) return fail("magnetometer instance must lie in 0..3");
  if (px4_battery_instance < 0 || px4_battery_instance > 1) {
    return fail("PX4 battery instance must be 0 or 1");
  }
  return true;
}

SymmetricPolarForm SymmetricPolarFactor(const Eigen::Matrix3d& a) {
  if (!a.allFinite()) throw InputError("correction matrix has non-finite entries");
  if (!(a.determinant() > 0)) {
    throw InputError("correction matrix must have a positive determinant (no reflection)");
  }
  // A = W·Σ·Vᵀ  =>  A = (W·Vᵀ)·(V·Σ·Vᵀ) = U·P.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  SymmetricPolarForm f;
  f.rotation = svd.matrixU() * svd.matrixV().transpose();
  f.p = svd.matrixV() * svd.singularValues().asDiagonal() * svd.matrixV().transpose();
  f.p = 0.5 * (f.p + f.p.transpose());
  const double c = std::clamp(0.5 * (f.rotation.trace() - 1.0), -1.0, 1.0);
  f.rotation_angle_rad = std::acos(c);
  return f;
}

std::string ExportCHeader(const SensorModel& model, const std::vector<std::string>& channel_names,
                          const ExportOptions& options) {
  CheckModelAndOptions(model, options);
  const std::vector<std::string> names = NamesOrDefault(model, channel_names);
  const magcal_corrector_params p = ToCorrectorParams(model);
  const std::string& pre = options.symbol_prefix;
  std::string upper = pre;
  for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  const int k = model.num_channels();
  std::ostringstream os;
  os << "/*\n * Magnetometer calibration exported by magcal (magcal export --format c-header)";
  if (!options.source.empty()) os << "\n * from " << CommentSafe(options.source);
  os << ".\n *\n"
        " *     field_nT = A * (raw_nT - bias_nT - S * u)\n"
        " *\n"
        " * raw_nT: the raw reading in the sensor frame (nT); u: the telemetry channels below, "
        "each\n"
        " * in its own unit; A = T^-1 (lower-triangular, dimensionless); bias_nT (nT); S (nT per\n"
        " * channel unit). C99, no allocation. Gives the same bits as magcal::Corrector when\n"
        " * compiled without floating-point contraction (-ffp-contract=off on GCC/Clang).\n";
  os << " *\n * Channels (u[k]), each in the unit S was fitted in:";
  if (k == 0) os << " none.";
  for (int i = 0; i < k; ++i) {
    os << "\n *   u[" << i << "] = " << CommentSafe(names[i]) << " ["
       << CommentSafe(UnitOrUnknown(options, i)) << "]";
  }
  os << "\n *\n * A magnitude fit cannot see a rotation: the corrected vectors may be 1-2 deg off "
        "the body\n * frame (align the frame with attitude data if it matters).";
  for (const auto& n : options.notes) os << "\n * NOTE: " << CommentSafe(n);
  os << "\n */\n";
  os << "#ifndef " << upper << "_H_\n#define " << upper << "_H_\n\n";
  os << "#define " << upper << "_NUM_CHANNELS " << k << "\n";
  if (k > 0) {
    os << "#define " << upper << "_CHANNEL_NAMES {";
    for (int i = 0; i < k; ++i) os << (i ? ", " : "") << '"' << CString(names[i]) << '"';
    os << "}\n";
  }
  os << "\n/* A = T^-1, row-major: a[3*row + col]. */\n";
  os << "static const double " << pre << "_a[9] = {\n";
  for (int r = 0; r < 3; ++r) {
    os << "    " << Exact(p.a[3 * r]) << ", " << Exact(p.a[3 * r + 1]) << ", "
       << Exact(p.a[3 * r + 2]) << (r < 2 ? ",\n" : "};\n");
  }
  os << "/* Hard-iron bias, sensor frame (nT). */\n";
  os << "static const double " << pre << "_bias_nT[3] = {" << Exact(p.bias_nT[0]) << ", "
     << Exact(p.bias_nT[1]) << ", " << Exact(p.bias_nT[2]) << "};\n";
  if (k > 0) {
    os << "/* S channel by channel: s[3*k + axis] (nT per channel unit). */\n";
    os << "static const double " << pre << "_s_nT_per_unit[" << 3 * k << "] = {";
    for (int i = 0; i < k; ++i) {
      os << "\n    " << Exact(p.s_nT_per_unit[3 * i]) << ", " << Exact(p.s_nT_per_unit[3 * i + 1])
         << ", " << Exact(p.s_nT_per_unit[3 * i + 2]) << (i + 1 < k ? "," : "") << " /* "
         << CommentSafe(names[i]) << " */";
    }
    os << "};\n";
  } else {
    os << "/* No telemetry channels: no S. */\n";
  }
  os << "\n";
  os << "/* Corrects one sample: raw_nT (3, nT), u (" << upper
     << "_NUM_CHANNELS values; may be NULL if\n * there are none) -> out_nT (3, nT). out_nT may "
        "alias raw_nT. */\n";
  os << "static inline void " << pre
     << "_correct(const double raw_nT[3], const double* u, double out_nT[3]) {\n";
  os << "  double d0 = raw_nT[0] - " << pre << "_bias_nT[0];\n";
  os << "  double d1 = raw_nT[1] - " << pre << "_bias_nT[1];\n";
  os << "  double d2 = raw_nT[2] - " << pre << "_bias_nT[2];\n";
  if (k > 0) {
    os << "  int k;\n";
    os << "  for (k = 0; k < " << upper << "_NUM_CHANNELS; ++k) {\n";
    os << "    const double* s = " << pre << "_s_nT_per_unit + 3 * k;\n";
    os << "    d0 = d0 - s[0] * u[k];\n";
    os << "    d1 = d1 - s[1] * u[k];\n";
    os << "    d2 = d2 - s[2] * u[k];\n";
    os << "  }\n";
  } else {
    os << "  (void)u;\n";
  }
  os << "  {\n    const double* a = " << pre << "_a;\n";
  os << "    const double o0 = a[0] * d0 + a[1] * d1 + a[2] * d2;\n";
  os << "    const double o1 = a[3] * d0 + a[4] * d1 + a[5] * d2;\n";
  os << "    const double o2 = a[6] * d0 + a[7] * d1 + a[8] * d2;\n";
  os << "    out_nT[0] = o0;\n    out_nT[1] = o1;\n    out_nT[2] = o2;\n  }\n}\n\n";
  os << "#endif /* " << upper << "_H_ */\n";
  return os.str();
}

std::string ExportPx4Params(const SensorModel& model, const std::vector<std::string>& channel_names,
                            const ExportOptions& options) {
  CheckModelAndOptions(model, options);
  const std::vector<std::string> names = NamesOrDefault(model, channel_names);
  const AutopilotForm f = MakeAutopilotForm(model, names, options);
  const std::string cal = "CAL_MAG" + std::to_string(options.instance) + "_";
  std::ostringstream os;
  os << "# PX4 magnetometer calibration exported by magcal";
  if (!options.source.empty()) os << " from " << options.source;
  os << "\n# QGroundControl parameter file (Vehicle-Id, Component-Id, Name, Value, Type: 9 = "
        "float, 6 = int32).\n"
        "# PX4 applies (src/lib/sensor_calibration/Magnetometer.hpp, Correct()):\n"
        "#   corrected = R_board * SCALE * ((raw + power * COMP) - OFF),  raw in gauss,\n"
        "#   SCALE = [XSCALE XODIAG YODIAG; XODIAG YSCALE ZODIAG; YODIAG ZODIAG ZSCALE].\n"
        "# Hence OFF = bias (gauss), SCALE = P (below), COMP = -S(:,channel) in gauss per power "
        "unit:\n"
        "#   current: power = battery current in kA (COMP in G/kA); throttle: power = throttle "
        "0..1 (COMP in G).\n"
        "# Keep your CAL_MAG"
     << options.instance
     << "_ID and _ROT: this file does not set the device id or the board rotation.\n";
  os << LimitsComment(f, "PX4");
  os << NotesComment(options);
  os << "# Vehicle-Id\tComponent-Id\tName\tValue\tType\n";
  auto row = [&os](const std::string& name, const std::string& value, int type) {
    os << "1\t1\t" << name << '\t' << value << '\t' << type << '\n';
  };
  const char axes[3] = {'X', 'Y', 'Z'};
  for (int i = 0; i < 3; ++i) {
    row(cal + axes[i] + "OFF", Float32Text(f.bias_nT[i] / kNanoteslaPerGauss), 9);
  }
  for (int i = 0; i < 3; ++i) row(cal + axes[i] + "SCALE", Float32Text(f.polar.p(i, i)), 9);
  row(cal + "XODIAG", Float32Text(f.polar.p(0, 1)), 9);
  row(cal + "YODIAG", Float32Text(f.polar.p(0, 2)), 9);
  row(cal + "ZODIAG", Float32Text(f.polar.p(1, 2)), 9);
  int comp_type = 0;
  Eigen::Vector3d comp = Eigen::Vector3d::Zero();
  if (f.comp_channel >= 0) {
    const Eigen::Vector3d s = model.s_nT_per_unit.col(f.comp_channel);
    if (options.compensation_type == CompensationType::kCurrent) {
      comp = -s * 1000.0 / kNanoteslaPerGauss;  // nT/A -> G/kA
      comp_type = 2 + options.px4_battery_instance;
    } else {
      comp = -s / kNanoteslaPerGauss;  // nT per unit throttle -> G
      comp_type = 1;
    }
  }
  for (int i = 0; i < 3; ++i) row(cal + axes[i] + "COMP", Float32Text(comp[i]), 9);
  row("CAL_MAG_COMP_TYP", std::to_string(comp_type), 6);
  return os.str();
}

std::string ExportArduPilotParams(const SensorModel& model,
                                  const std::vector<std::string>& channel_names,
                                  const ExportOptions& options) {
  CheckModelAndOptions(model, options);
  if (options.instance > 2) throw InputError("ArduPilot compass instance must lie in 0..2");
  const std::vector<std::string> names = NamesOrDefault(model, channel_names);
  const AutopilotForm f = MakeAutopilotForm(model, names, options);
  const std::string n = options.instance == 0 ? "" : std::to_string(options.instance + 1);
  std::ostringstream os;
  os << "# ArduPilot compass calibration exported by magcal";
  if (!options.source.empty()) os << " from " << options.source;
  os << "\n# Parameter file (NAME,VALUE; Mission Planner / MAVProxy). ArduPilot applies\n"
        "# (libraries/AP_Compass/AP_Compass_Backend.cpp, correct_field()), in milligauss:\n"
        "#   corrected = M * (raw + OFS) + MOT * (current in A, or throttle 0..1),\n"
        "#   M = [DIA_X ODI_X ODI_Y; ODI_X DIA_Y ODI_Z; ODI_Y ODI_Z DIA_Z].\n"
        "# Hence OFS = -bias (mGauss), M = P (below), MOT = -P * S(:,channel) (mGauss/A, or "
        "mGauss at full throttle).\n"
        "# COMPASS_SCALE is written as 1 (ArduPilot multiplies by it within 0.8..1.3, so a scale\n"
        "# left in use would scale this calibration again).\n";
  os << LimitsComment(f, "ArduPilot");
  os << NotesComment(options);
  const char axes[3] = {'X', 'Y', 'Z'};
  for (int i = 0; i < 3; ++i) {
    os << "COMPASS_OFS" << n << '_' << axes[i] << ','
       << Float32Text(-f.bias_nT[i] / kNanoteslaPerMilligauss) << '\n';
  }
  for (int i = 0; i < 3; ++i) {
    os << "COMPASS_DIA" << n << '_' << axes[i] << ',' << Float32Text(f.polar.p(i, i)) << '\n';
  }
  os << "COMPASS_ODI" << n << "_X," << Float32Text(f.polar.p(0, 1)) << '\n';
  os << "COMPASS_ODI" << n << "_Y," << Float32Text(f.polar.p(0, 2)) << '\n';
  os << "COMPASS_ODI" << n << "_Z," << Float32Text(f.polar.p(1, 2)) << '\n';
  os << "COMPASS_SCALE" << n << ",1\n";
  Eigen::Vector3d mot = Eigen::Vector3d::Zero();
  int motct = 0;
  if (f.comp_channel >= 0) {
    mot = -(f.polar.p * model.s_nT_per_unit.col(f.comp_channel)) / kNanoteslaPerMilligauss;
    motct = options.compensation_type == CompensationType::kCurrent ? 2 : 1;
  }
  for (int i = 0; i < 3; ++i) {
    os << "COMPASS_MOT" << n << '_' << axes[i] << ',' << Float32Text(mot[i]) << '\n';
  }
  os << "COMPASS_MOTCT," << motct << '\n';
  return os.str();
}

std::string ExportCorrectorJson(const SensorModel& model,
                                const std::vector<std::string>& channel_names,
                                const ExportOptions& options) {
  CheckModelAndOptions(model, options);
  const std::vector<std::string> names = NamesOrDefault(model, channel_names);
  const Eigen::Matrix3d a = model.Correction();
  nlohmann::ordered_json j;
  j["schema"] = "magcal-corrector/1";
  j["equation"] = "field_nT = A * (raw_nT - bias_nT - S * u)";
  if (!options.source.empty()) j["source"] = options.source;
  j["channels"] = names;
  {
    std::vector<std::string> units;
    for (int k = 0; k < model.num_channels(); ++k) {
      const auto i = static_cast<std::size_t>(k);
      units.push_back(i < options.channel_units.size() ? options.channel_units[i] : "");
    }
    j["channel_units"] = units;
  }
  if (!options.notes.empty()) j["notes"] = options.notes;
  j["a_matrix"] = nlohmann::ordered_json::array();
  for (int r = 0; r < 3; ++r) j["a_matrix"].push_back({a(r, 0), a(r, 1), a(r, 2)});
  j["bias_nT"] = {model.bias_nT.x(), model.bias_nT.y(), model.bias_nT.z()};
  j["s_nT_per_unit"] = nlohmann::ordered_json::object();
  for (int k = 0; k < model.num_channels(); ++k) {
    j["s_nT_per_unit"][names[static_cast<std::size_t>(k)]] = {
        model.s_nT_per_unit(0, k), model.s_nT_per_unit(1, k), model.s_nT_per_unit(2, k)};
  }
  nlohmann::ordered_json params = nlohmann::ordered_json::object();
  const Eigen::VectorXd packed = model.Pack();
  const std::vector<std::string> pnames = SensorModel::ParameterNames(names);
  for (Eigen::Index i = 0; i < packed.size(); ++i) params[pnames[i]] = packed[i];
  j["parameters"] = params;
  return j.dump(2) + "\n";
}

std::string ExportCalibration(const SensorModel& model,
                              const std::vector<std::string>& channel_names, ExportFormat format,
                              const ExportOptions& options) {
  switch (format) {
    case ExportFormat::kJson:
      return ExportCorrectorJson(model, channel_names, options);
    case ExportFormat::kCHeader:
      return ExportCHeader(model, channel_names, options);
    case ExportFormat::kPx4:
      return ExportPx4Params(model, channel_names, options);
    case ExportFormat::kArduPilot:
      return ExportArduPilotParams(model, channel_names, options);
  }
  throw std::logic_error("ExportCalibration: an ExportFormat value outside the enum");
}

}  // namespace magcal
