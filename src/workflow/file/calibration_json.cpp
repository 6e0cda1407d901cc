#include "magcal/workflow/file/calibration_json.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "file/alignment_json.h"
#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/io/atomic_file.h"
#include "magcal/io/bounded_json.h"
#include "magcal/io/units.h"
#include "magcal/version.h"

namespace magcal::workflow {
namespace {

using json = nlohmann::ordered_json;

// Enum names as written in the file: estimation's ToString() spellings, the one table of each.
template <typename E, std::size_t N>
E ParseEnum(const std::string& s, const E (&values)[N], const std::string& where,
            const std::string& source) {
  for (E v : values) {
    if (s == ToString(v)) return v;
  }
  std::string list;
  for (E v : values) list += (list.empty() ? "" : ", ") + std::string(ToString(v));
  throw InputError(where + ": unknown value '" + s + "' (expected " + list + ")", source);
}

template <typename E>
std::string EnumName(E e) {
  return std::string(ToString(e));
}

constexpr FitStatus kStatuses[] = {FitStatus::kConverged, FitStatus::kMaxIterations,
                                   FitStatus::kFailed, FitStatus::kRefused};
constexpr DiagnosticSeverity kSeverities[] = {
    DiagnosticSeverity::kInfo, DiagnosticSeverity::kWarning, DiagnosticSeverity::kError};
constexpr ReferenceMode kReferenceModes[] = {ReferenceMode::kGiven,
                                             ReferenceMode::kUnknownConstant};

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json Vec(const Eigen::Ref<const Eigen::VectorXd>& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(Num(v[i]));
  return a;
}

json Mat(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  json a = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    json row = json::array();
    // Element access, not m.row(r): a row of an R×0 matrix offsets its null data pointer, which
    // is undefined behaviour (clang's UBSan flags it).
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(Num(m(r, c)));
    a.push_back(std::move(row));
  }
  return a;
}

// Accessors with error messages naming the JSON path.
struct Reader {
  std::string source;

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    throw InputError(path + ": " + what, source);
  }
  const json& At(const json& j, const std::string& key, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object");
    auto it = j.find(key);
    if (it == j.end()) Fail(path + "." + key, "missing");
    return *it;
  }
  double Double(const json& j, const std::string& path) const {
    if (j.is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (!j.is_number()) Fail(path, "expected a number");
    return j.get<double>();
  }
  double Double(const json& j, const std::string& key, const std::string& path) const {
    return Double(At(j, key, path), path + "." + key);
  }
  std::string String(const json& j, const std::string& key, const std::string& path) const {
    const json& v = At(j, key, path);
    if (!v.is_string()) Fail(path + "." + key, "expected a string");
    return v.get<std::string>();
  }
  std::string OptString(const json& j, const std::string& key) const {
    auto it = j.find(key);
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  }
  Eigen::VectorXd Vector(const json& j, const std::string& path, Eigen::Index n = -1) const {
    if (!j.is_array()) Fail(path, "expected an array");
    if (n >= 0 && static_cast<Eigen::Index>(j.size()) != n) {
      Fail(path, "expected " + std::to_string(n) + " numbers, found " + std::to_string(j.size()));
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
    for (std::size_t i = 0; i < j.size(); ++i) {
      v[static_cast<Eigen::Index>(i)] = Double(j[i], path + "[" + std::to_string(i) + "]");
    }
    return v;
  }
  Eigen::MatrixXd Matrix(const json& j, const std::string& path, Eigen::Index rows,
                         Eigen::Index cols) const {
    if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != rows) {
      Fail(path, "expected an array of " + std::to_string(rows) + " rows");
    }
    Eigen::MatrixXd m(rows, cols);
    for (Eigen::Index r = 0; r < rows; ++r) {
      const Eigen::VectorXd v =
          Vector(j[static_cast<std::size_t>(r)], path + "[" + std::to_string(r) + "]", cols);
      for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = v[c];  // not m.row(r): see Mat()
    }
    return m;
  }
  std::vector<std::string> Strings(const json& j, const std::string& path) const {
    if (!j.is_array()) Fail(path, "expected an array of strings");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < j.size(); ++i) {
      if (!j[i].is_string()) Fail(path + "[" + std::to_string(i) + "]", "expected a string");
      out.push_back(j[i].get<std::string>());
    }
    return out;
  }
};

json NamedParameters(const SensorModel& m, const Eigen::VectorXd& packed,
                     const std::vector<std::string>& channels) {
  // `packed` is either m.Pack() (values) or the σ of the packed vector.
  json p;
  p["a"] = Num(packed[param::kA]);
  p["b"] = Num(packed[param::kB]);
  p["c"] = Num(packed[param::kC]);
  p["rho_rad"] = Num(packed[param::kRho]);
  p["phi_rad"] = Num(packed[param::kPhi]);
  p["lambda_rad"] = Num(packed[param::kLambda]);
  p["bias_nT"] = Vec(packed.segment<3>(param::kBiasX));
  json s = json::object();
  for (int k = 0; k < m.num_channels(); ++k) {
    s[channels[static_cast<std::size_t>(k)]] = Vec(packed.segment<3>(param::S(k, 0)));
  }
  p["s_nT_per_unit"] = s;
  return p;
}

Eigen::VectorXd ReadNamed(const Reader& rd, const json& p, const std::string& path,
                          const std::vector<std::string>& channels) {
  const int k = static_cast<int>(channels.size());
  Eigen::VectorXd v(NumParameters(k));
  const char* names[] = {"a", "b", "c", "rho_rad", "phi_rad", "lambda_rad"};
  for (int i = 0; i < 6; ++i) v[i] = rd.Double(p, names[i], path);
  v.segment<3>(param::kBiasX) = rd.Vector(rd.At(p, "bias_nT", path), path + ".bias_nT", 3);
  const json& s = rd.At(p, "s_nT_per_unit", path);
  if (!s.is_object() || static_cast<int>(s.size()) != k) {
    rd.Fail(path + ".s_nT_per_unit",
            "expected an object with one entry per channel (" + std::to_string(k) + ")");
  }
  for (int c = 0; c < k; ++c) {
    const auto& name = channels[static_cast<std::size_t>(c)];
    v.segment<3>(param::S(c, 0)) =
        rd.Vector(rd.At(s, name, path + ".s_nT_per_unit"), path + ".s_nT_per_unit." + name, 3);
  }
  return v;
}

json LevelToJson(const FitResult& r, bool selected) {
  json j;
  const Eigen::VectorXd packed = r.model.Pack();
  const int np = r.model.num_parameters();
  j["level"] = EnumName(r.level);
  j["selected"] = selected;
  j["parameters"] = NamedParameters(r.model, packed, r.channel_names);
  Eigen::VectorXd sigma = r.sigma.size() == np ? r.sigma : Eigen::VectorXd::Zero(np);
  j["sigma"] = NamedParameters(r.model, sigma, r.channel_names);
  const MatrixOffsetForm mo = r.model.ToMatrixOffset();
  j["matrix_offset"] = {
      {"a_matrix", Mat(mo.a_matrix)},
      {"offset_nT", Vec(mo.offset_nT)},
      {"s_nT_per_unit", Mat(mo.s_nT_per_unit)},
      {"convention", "B_nT = a_matrix * (raw_nT - offset_nT - s_nT_per_unit * u)"}};
  j["parameter_names"] = r.parameter_names.size() == static_cast<std::size_t>(np)
                             ? r.parameter_names
                             : SensorModel::ParameterNames(r.channel_names);
  std::vector<bool> est = r.estimated;
  if (est.size() != static_cast<std::size_t>(np)) est.assign(static_cast<std::size_t>(np), false);
  j["estimated"] = est;
  j["packed"] = Vec(packed);
  j["packed_sigma"] = Vec(sigma);
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(np, np);
  j["covariance"] =
      Mat(r.covariance.rows() == np && r.covariance.cols() == np ? r.covariance : zero);
  j["correlation"] = Mat(r.correlation.rows() == np && r.correlation.cols() == np
                             ? r.correlation
                             : Eigen::MatrixXd::Identity(np, np));
  j["reference"] = {{"mode", EnumName(r.reference)},
                    {"estimated_nT", Num(r.reference_nT)},
                    {"estimated_sigma_nT", Num(r.reference_sigma_nT)}};
  j["metrics"] = {{"num_samples", r.num_samples},
                  {"rmse_before_nT", Num(r.rmse_before_nT)},
                  {"rmse_after_nT", Num(r.rmse_after_nT)},
                  {"rmse_all_nT", Num(r.rmse_all_nT)},
                  {"bic", Num(r.bic)},
                  {"noise_variance_nT2", Num(r.noise_variance_nT2)},
                  {"angular_accuracy_deg",
                   {{"before_at_20000_nT", Num(AngularAccuracyDeg(r.rmse_before_nT, 20000.0))},
                    {"before_at_50000_nT", Num(AngularAccuracyDeg(r.rmse_before_nT, 50000.0))},
                    {"after_at_20000_nT", Num(AngularAccuracyDeg(r.rmse_after_nT, 20000.0))},
                    {"after_at_50000_nT", Num(AngularAccuracyDeg(r.rmse_after_nT, 50000.0))}}}};
  j["outliers"] = r.outliers;
  // The model terms (docs/estimation.md §7), only when a term is present.
  if (r.time_shift_s != 0 || r.time_shift_sigma_s != 0 || !r.temperature_channel.empty() ||
      r.temperature_scale_per_degC.cwiseAbs().maxCoeff() > 0) {
    j["terms"] = {{"time_shift_s", Num(r.time_shift_s)},
                  {"time_shift_sigma_s", Num(r.time_shift_sigma_s)},
                  {"temperature_channel", r.temperature_channel},
                  {"temperature_reference_degC", Num(r.temperature_reference_degC)},
                  {"temperature_scale_per_degC", Vec(r.temperature_scale_per_degC)},
                  {"temperature_scale_sigma_per_degC", Vec(r.temperature_scale_sigma_per_degC)}};
  }
  if (r.has_bias_drift) {
    j["bias_drift"] = {{"nT_per_day", Vec(r.bias_drift_nT_per_day)},
                       {"sigma_nT_per_day", Vec(r.bias_drift_sigma_nT_per_day)},
                       {"reference_time_s", Num(r.bias_drift_reference_time_s)}};
  }
  if (r.alignment.estimated) j["alignment"] = detail::AlignmentToJson(r.alignment);
  json diags = json::array();
  for (const auto& d : r.diagnostics) {
    diags.push_back({{"severity", EnumName(d.severity)},
                     {"code", d.code},
                     {"message", d.message},
                     {"value", Num(d.value)},
                     {"threshold", Num(d.threshold)}});
  }
  j["diagnostics"] = diags;
  j["summary"] = {
      {"status", EnumName(r.summary.status)},    {"message", r.summary.message},
      {"iterations", r.summary.iterations},      {"initial_cost", Num(r.summary.initial_cost)},
      {"final_cost", Num(r.summary.final_cost)}, {"time_s", Num(r.summary.time_s)}};
  return j;
}

// field.scale_to_nT must be what field.unit means (any positive finite scale for counts); returns
// the unit.
io::FieldUnit CheckFieldScale(const Reader& rd, const std::string& unit, double scale) {
  if (!(std::isfinite(scale) && scale > 0)) {
    rd.Fail("$.field.scale_to_nT", "expected a positive finite number of nT per unit");
  }
  io::FieldUnit u;
  try {
    u = io::ParseFieldUnit(unit);
  } catch (const InputError& e) {
    rd.Fail("$.field.unit", e.message());
  }
  if (u == io::FieldUnit::kCounts) return u;
  const double want = io::NanoteslaPerUnit(u);
  if (std::abs(scale - want) > 1e-9 * want) {
    rd.Fail("$.field.scale_to_nT",
            "is " + Num(scale).dump() + " but 1 " + unit + " is " + Num(want).dump() + " nT");
  }
  return u;
}

/// A level's `bias_drift` object (json-schema.md) into `r`.
void BiasDriftFromJson(const Reader& rd, const json& t, const std::string& path, FitResult* r) {
  const std::string tp = path + ".bias_drift";
  for (const char* key : {"nT_per_day", "sigma_nT_per_day"}) {
    const json& v = rd.At(t, key, tp);
    if (!v.is_array() || v.size() != 3) rd.Fail(tp + "." + key, "expected 3 numbers");
    Eigen::Vector3d x;
    for (int a = 0; a < 3; ++a) {
      if (!v[static_cast<std::size_t>(a)].is_number()) rd.Fail(tp + "." + key, "expected numbers");
      x[a] = v[static_cast<std::size_t>(a)].get<double>();
    }
    (std::string(key) == "nT_per_day" ? r->bias_drift_nT_per_day : r->bias_drift_sigma_nT_per_day) =
        x;
  }
  r->bias_drift_reference_time_s = rd.Double(t, "reference_time_s", tp);
  r->has_bias_drift = true;
}

FitResult LevelFromJson(const Reader& rd, const json& j, const std::string& path,
                        const std::vector<std::string>& channels) {
  FitResult r;
  r.level =
      ParseEnum<ModelLevel>(rd.String(j, "level", path), kModelLevels, path + ".level", rd.source);
  r.channel_names = channels;
  const int np = NumParameters(static_cast<int>(channels.size()));
  const Eigen::VectorXd packed =
      ReadNamed(rd, rd.At(j, "parameters", path), path + ".parameters", channels);
  r.model = SensorModel::Unpack(packed);
  r.sigma = ReadNamed(rd, rd.At(j, "sigma", path), path + ".sigma", channels);
  r.parameter_names = rd.Strings(rd.At(j, "parameter_names", path), path + ".parameter_names");
  if (static_cast<int>(r.parameter_names.size()) != np) {
    rd.Fail(path + ".parameter_names", "expected " + std::to_string(np) + " names");
  }
  const json& est = rd.At(j, "estimated", path);
  if (!est.is_array() || static_cast<int>(est.size()) != np) {
    rd.Fail(path + ".estimated", "expected " + std::to_string(np) + " booleans");
  }
  for (const auto& e : est) {
    if (!e.is_boolean()) rd.Fail(path + ".estimated", "expected booleans");
    r.estimated.push_back(e.get<bool>());
  }
  r.covariance = rd.Matrix(rd.At(j, "covariance", path), path + ".covariance", np, np);
  r.correlation = rd.Matrix(rd.At(j, "correlation", path), path + ".correlation", np, np);
  const json& ref = rd.At(j, "reference", path);
  r.reference = ParseEnum<ReferenceMode>(rd.String(ref, "mode", path + ".reference"),
                                         kReferenceModes, path + ".reference.mode", rd.source);
  r.reference_nT = rd.Double(ref, "estimated_nT", path + ".reference");
  r.reference_sigma_nT = rd.Double(ref, "estimated_sigma_nT", path + ".reference");
  const json& m = rd.At(j, "metrics", path);
  const json& ns = rd.At(m, "num_samples", path + ".metrics");
  if (!ns.is_number_integer()) rd.Fail(path + ".metrics.num_samples", "expected an integer");
  r.num_samples = ns.get<Eigen::Index>();
  r.rmse_before_nT = rd.Double(m, "rmse_before_nT", path + ".metrics");
  r.rmse_after_nT = rd.Double(m, "rmse_after_nT", path + ".metrics");
  r.rmse_all_nT = rd.Double(m, "rmse_all_nT", path + ".metrics");
  r.bic = rd.Double(m, "bic", path + ".metrics");
  if (auto nv = m.find("noise_variance_nT2"); nv != m.end()) {  // optional: older files lack it
    r.noise_variance_nT2 = rd.Double(m, "noise_variance_nT2", path + ".metrics");
    if (!(r.noise_variance_nT2 >= 0)) {
      rd.Fail(path + ".metrics.noise_variance_nT2", "expected a variance >= 0 (nT^2)");
    }
  }
  if (j.contains("terms")) {
    const json& t = rd.At(j, "terms", path);
    const std::string tp = path + ".terms";
    r.time_shift_s = rd.Double(t, "time_shift_s", tp);
    r.time_shift_sigma_s = rd.Double(t, "time_shift_sigma_s", tp);
    r.temperature_channel = rd.String(t, "temperature_channel", tp);
    r.temperature_reference_degC = rd.Double(t, "temperature_reference_degC", tp);
    for (const char* key : {"temperature_scale_per_degC", "temperature_scale_sigma_per_degC"}) {
      const json& v = rd.At(t, key, tp);
      if (!v.is_array() || v.size() != 3) rd.Fail(tp + "." + key, "expected 3 numbers");
      Eigen::Vector3d k;
      for (int a = 0; a < 3; ++a) {
        if (!v[static_cast<std::size_t>(a)].is_number())
          rd.Fail(tp + "." + key, "expected numbers");
        k[a] = v[static_cast<std::size_t>(a)].get<double>();
      }
      (std::string(key) == "temperature_scale_per_degC" ? r.temperature_scale_per_degC
                                                        : r.temperature_scale_sigma_per_degC) = k;
    }
  }
  if (j.contains("bias_drift")) BiasDriftFromJson(rd, rd.At(j, "bias_drift", path), path, &r);
  if (j.contains("alignment")) {
    r.alignment = detail::AlignmentFromJson(j.at("alignment"), path + ".alignment", rd.source);
  }
  const json& out = rd.At(j, "outliers", path);
  if (!out.is_array()) rd.Fail(path + ".outliers", "expected an array of sample indices");
  for (const auto& o : out) {
    if (!o.is_number_integer()) rd.Fail(path + ".outliers", "expected integers");
    r.outliers.push_back(o.get<Eigen::Index>());
  }
  const json& diags = rd.At(j, "diagnostics", path);
  if (!diags.is_array()) rd.Fail(path + ".diagnostics", "expected an array");
  for (std::size_t i = 0; i < diags.size(); ++i) {
    const std::string dp = path + ".diagnostics[" + std::to_string(i) + "]";
    Diagnostic d;
    d.severity = ParseEnum<DiagnosticSeverity>(rd.String(diags[i], "severity", dp), kSeverities,
                                               dp + ".severity", rd.source);
    d.code = rd.String(diags[i], "code", dp);
    d.message = rd.String(diags[i], "message", dp);
    d.value = rd.Double(diags[i], "value", dp);
    d.threshold = rd.Double(diags[i], "threshold", dp);
    r.diagnostics.push_back(std::move(d));
  }
  const json& s = rd.At(j, "summary", path);
  r.summary.status = ParseEnum<FitStatus>(rd.String(s, "status", path + ".summary"), kStatuses,
                                          path + ".summary.status", rd.source);
  r.summary.message = rd.String(s, "message", path + ".summary");
  const json& it = rd.At(s, "iterations", path + ".summary");
  if (!it.is_number_integer()) rd.Fail(path + ".summary.iterations", "expected an integer");
  r.summary.iterations = it.get<int>();
  r.summary.initial_cost = rd.Double(s, "initial_cost", path + ".summary");
  r.summary.final_cost = rd.Double(s, "final_cost", path + ".summary");
  r.summary.time_s = rd.Double(s, "time_s", path + ".summary");
  return r;
}

constexpr BinKind kBinKinds[] = {BinKind::kDays, BinKind::kWeek, BinKind::kMonth, BinKind::kColumn};

// The per-bin part (binned fits): what the bins are, and each bin's bounds, model and σ.
json BinsToJson(const CalibrationBins& b, const std::vector<std::string>& channels) {
  json j;
  j["by"] = EnumName(b.spec.kind);
  j["width_days"] = Num(b.spec.kind == BinKind::kDays ? b.spec.width_days : 0.0);
  j["column"] = b.spec.column;
  j["per_bin"] = ToString(b.per_bin);
  json flags = json::array();
  for (bool f : b.per_bin_parameters) flags.push_back(f);
  j["per_bin_parameters"] = flags;
  json list = json::array();
  for (const BinFit& f : b.bins) {
    const bool timed = b.spec.kind != BinKind::kColumn || f.info.end_s > f.info.begin_s;
    list.push_back({{"label", f.info.label},
                    {"begin_s", Num(f.info.begin_s)},
                    {"end_s", Num(f.info.end_s)},
                    {"begin_utc", timed ? FormatIso8601Utc(f.info.begin_s, 3) : ""},
                    {"end_utc", timed ? FormatIso8601Utc(f.info.end_s, 3) : ""},
                    {"column_value", Num(f.info.column_value)},
                    {"num_samples", f.info.num_samples},
                    {"rmse_nT", Num(f.rmse_nT)},
                    {"reference_nT", Num(f.reference_nT)},
                    {"parameters", NamedParameters(f.model, f.model.Pack(), channels)},
                    {"sigma", NamedParameters(f.model, f.sigma, channels)}});
  }
  j["list"] = list;
  return j;
}

CalibrationBins BinsFromJson(const Reader& rd, const json& j,
                             const std::vector<std::string>& channels) {
  CalibrationBins b;
  b.spec.kind = ParseEnum(rd.String(j, "by", "$.bins"), kBinKinds, "$.bins.by", rd.source);
  b.spec.width_days = rd.Double(j, "width_days", "$.bins");
  if (b.spec.kind != BinKind::kDays) b.spec.width_days = 1.0;
  b.spec.column = rd.String(j, "column", "$.bins");
  try {
    b.per_bin = ParseParameterGroups(rd.String(j, "per_bin", "$.bins"));
  } catch (const InputError& e) {
    rd.Fail("$.bins.per_bin", e.message());
  }
  const int np = NumParameters(static_cast<int>(channels.size()));
  const json& flags = rd.At(j, "per_bin_parameters", "$.bins");
  if (!flags.is_array() || static_cast<int>(flags.size()) != np) {
    rd.Fail("$.bins.per_bin_parameters", "expected " + std::to_string(np) + " booleans");
  }
  for (const auto& f : flags) {
    if (!f.is_boolean()) rd.Fail("$.bins.per_bin_parameters", "expected booleans");
    b.per_bin_parameters.push_back(f.get<bool>());
  }
  const json& list = rd.At(j, "list", "$.bins");
  if (!list.is_array()) rd.Fail("$.bins.list", "expected an array");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string p = "$.bins.list[" + std::to_string(i) + "]";
    BinFit f;
    f.info.label = rd.String(list[i], "label", p);
    f.info.begin_s = rd.Double(list[i], "begin_s", p);
    f.info.end_s = rd.Double(list[i], "end_s", p);
    f.info.column_value = rd.Double(list[i], "column_value", p);
    const json& n = rd.At(list[i], "num_samples", p);
    if (!n.is_number_unsigned()) rd.Fail(p + ".num_samples", "expected a count");
    f.info.num_samples = n.get<Eigen::Index>();
    f.rmse_nT = rd.Double(list[i], "rmse_nT", p);
    f.reference_nT = rd.Double(list[i], "reference_nT", p);
    f.model = SensorModel::Unpack(
        ReadNamed(rd, rd.At(list[i], "parameters", p), p + ".parameters", channels));
    f.sigma = ReadNamed(rd, rd.At(list[i], "sigma", p), p + ".sigma", channels);
    b.bins.push_back(std::move(f));
  }
  b.Check(static_cast<int>(channels.size()), rd.source);
  return b;
}

json StagedToJson(const StagedFitRecord& st) {
  json fixed = json::array();
  for (const FixedParameter& f : st.fixed) {
    fixed.push_back({{"name", f.name}, {"value", f.value ? Num(*f.value) : json(nullptr)}});
  }
  return {{"prior_file", st.prior_file},
          {"prior_sha256", st.prior_sha256},
          {"prior_level", st.prior_level},
          {"dropped_prior_channels", st.dropped_prior_channels},
          {"channels_not_in_prior", st.channels_not_in_prior},
          {"hold", ToString(st.hold)},
          {"fixed", fixed}};
}

StagedFitRecord StagedFromJson(const Reader& rd, const json& j) {
  const std::string p = "$.staged";
  StagedFitRecord st;
  st.prior_file = rd.String(j, "prior_file", p);
  st.prior_sha256 = rd.String(j, "prior_sha256", p);
  st.prior_level = rd.String(j, "prior_level", p);
  st.dropped_prior_channels =
      rd.Strings(rd.At(j, "dropped_prior_channels", p), p + ".dropped_prior_channels");
  st.channels_not_in_prior =
      rd.Strings(rd.At(j, "channels_not_in_prior", p), p + ".channels_not_in_prior");
  try {
    st.hold = ParseParameterGroups(rd.String(j, "hold", p));
  } catch (const InputError& e) {
    rd.Fail(p + ".hold", e.message());
  }
  const json& fixed = rd.At(j, "fixed", p);
  if (!fixed.is_array()) rd.Fail(p + ".fixed", "expected an array");
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const std::string fp = p + ".fixed[" + std::to_string(i) + "]";
    FixedParameter f;
    f.name = rd.String(fixed[i], "name", fp);
    const json& v = rd.At(fixed[i], "value", fp);
    if (!v.is_null()) f.value = rd.Double(v, fp + ".value");
    st.fixed.push_back(std::move(f));
  }
  return st;
}

std::string NowIso() {
  const std::time_t now = std::time(nullptr);
  return FormatIso8601Utc(static_cast<double>(now), 0);
}

}  // namespace

std::string_view ToString(CalibrationKind kind) {
  switch (kind) {
    case CalibrationKind::kCalibration:
      return "calibration";
    case CalibrationKind::kTruth:
      return "truth";
  }
  throw std::logic_error("unknown CalibrationKind");
}

CalibrationKind ParseCalibrationKind(std::string_view text, const std::string& context) {
  return ParseEnum<CalibrationKind>(std::string(text), kCalibrationKinds, context, "");
}

std::string_view ToString(ReferenceSource source) {
  switch (source) {
    case ReferenceSource::kNone:
      return "none";
    case ReferenceSource::kColumn:
      return "column";
    case ReferenceSource::kConstant:
      return "constant";
    case ReferenceSource::kUnknownConstant:
      return "unknown-constant";
    case ReferenceSource::kModel:
      return "model";
    case ReferenceSource::kSimulated:
      return "simulated";
  }
  throw std::logic_error("unknown ReferenceSource");
}

ReferenceSource ParseReferenceSource(std::string_view text, const std::string& context) {
  return ParseEnum<ReferenceSource>(std::string(text), kReferenceSources, context, "");
}

const FitResult& CalibrationFile::Selected() const {
  if (levels.empty()) throw InputError("the calibration file holds no model level");
  if (selected < 0 || static_cast<std::size_t>(selected) >= levels.size()) {
    throw InputError("the calibration file's selected level is out of range");
  }
  return levels[static_cast<std::size_t>(selected)];
}

const FitResult* CalibrationFile::Find(ModelLevel level) const {
  for (const auto& l : levels) {
    if (l.level == level) return &l;
  }
  return nullptr;
}

CalibrationFile MakeTruthFile(const SensorModel& model, const std::vector<std::string>& channels,
                              const std::vector<std::string>& channel_units) {
  CalibrationFile f;
  f.meta.kind = CalibrationKind::kTruth;
  f.meta.channel_names = channels;
  f.meta.channel_units = channel_units;
  f.meta.reference_source = ReferenceSource::kSimulated;
  FitResult r;
  r.level = ModelLevel::kFull;
  r.model = model;
  r.channel_names = channels;
  r.parameter_names = SensorModel::ParameterNames(channels);
  const int np = model.num_parameters();
  r.estimated.assign(static_cast<std::size_t>(np), true);
  r.covariance = Eigen::MatrixXd::Zero(np, np);
  r.sigma = Eigen::VectorXd::Zero(np);
  r.correlation = Eigen::MatrixXd::Identity(np, np);
  r.summary.status = FitStatus::kConverged;
  r.summary.message = "simulation truth (not a fit)";
  f.levels.push_back(std::move(r));
  f.selected = 0;
  return f;
}

std::string CalibrationToJsonText(const CalibrationFile& file) {
  const CalibrationMetadata& m = file.meta;
  json j;
  j["schema"] = std::string(kCalibrationSchema);
  j["kind"] = EnumName(m.kind);
  j["magcal_version"] =
      m.magcal_version.empty() ? std::string(MAGCAL_VERSION_STRING) : m.magcal_version;
  j["created_utc"] = m.created_utc.empty() ? NowIso() : m.created_utc;
  j["input"] = {{"file", m.input_file}, {"sha256", m.input_sha256}};
  json ch = json::array();
  for (std::size_t i = 0; i < m.channel_names.size(); ++i) {
    ch.push_back({{"name", m.channel_names[i]},
                  {"unit", i < m.channel_units.size() ? m.channel_units[i] : std::string()}});
  }
  j["channels"] = ch;
  j["field"] = {{"columns", m.field_columns},
                {"unit", EnumName(m.field_unit)},
                {"scale_to_nT", Num(m.field_scale_to_nT)}};
  j["reference"] = {{"source", EnumName(m.reference_source)},
                    {"detail", m.reference_detail},
                    {"constant_nT", Num(m.reference_constant_nT)},
                    {"model", m.reference_model},
                    {"tle_file", m.tle_file},
                    {"tle_satellite", m.tle_satellite}};
  // How the data were read (reused by apply, validate, report and track) and what was done to
  // messy rows.
  j["read"] = {
      {"time_column", m.time_column},     {"time_unit", m.time_unit},
      {"time_offset", m.time_offset},     {"telemetry_time_column", m.telemetry_time_column},
      {"max_gap_s", Num(m.max_gap_s)},    {"position_columns", m.position_columns},
      {"log_topic", m.log_topic},         {"log_instance", m.log_instance},
      {"log_as_logged", m.log_as_logged}, {"position_units", m.position_units},
      {"skipped_lines", m.skipped_lines}, {"duplicate_rows_dropped", m.duplicate_rows_dropped},
      {"rows_sorted", m.rows_sorted}};
  if (m.staged.Any()) j["staged"] = StagedToJson(m.staged);
  const std::string sel = file.levels.empty() ? std::string() : EnumName(file.Selected().level);
  j["selected_level"] = sel;
  json levels = json::array();
  for (std::size_t i = 0; i < file.levels.size(); ++i) {
    if (file.levels[i].channel_names != m.channel_names) {
      throw std::logic_error("internal: level " + std::to_string(i) +
                             " has other channel names than the file's metadata");
    }
    levels.push_back(LevelToJson(file.levels[i], static_cast<int>(i) == file.selected));
  }
  j["levels"] = levels;
  if (file.bins) j["bins"] = BinsToJson(*file.bins, m.channel_names);
  return j.dump(2) + "\n";
}

CalibrationFile CalibrationFromJsonText(std::string_view text, const std::string& source) {
  const json j = io::ParseOrderedJsonBounded(text, source);
  Reader rd{source};
  if (!j.is_object()) rd.Fail("$", "expected a JSON object");
  const std::string schema = rd.String(j, "schema", "$");
  if (schema != kCalibrationSchema) {
    rd.Fail("$.schema", "'" + schema + "' is not " + std::string(kCalibrationSchema) +
                            " (not a magcal calibration file, or a newer version)");
  }
  CalibrationFile f;
  CalibrationMetadata& m = f.meta;
  m.kind =
      ParseEnum<CalibrationKind>(rd.String(j, "kind", "$"), kCalibrationKinds, "$.kind", rd.source);
  m.magcal_version = rd.String(j, "magcal_version", "$");
  m.created_utc = rd.String(j, "created_utc", "$");
  const json& in = rd.At(j, "input", "$");
  m.input_file = rd.String(in, "file", "$.input");
  m.input_sha256 = rd.String(in, "sha256", "$.input");
  const json& ch = rd.At(j, "channels", "$");
  if (!ch.is_array()) rd.Fail("$.channels", "expected an array");
  for (std::size_t i = 0; i < ch.size(); ++i) {
    const std::string p = "$.channels[" + std::to_string(i) + "]";
    m.channel_names.push_back(rd.String(ch[i], "name", p));
    m.channel_units.push_back(rd.String(ch[i], "unit", p));
    for (std::size_t k = 0; k < i; ++k) {
      if (m.channel_names[k] == m.channel_names[i]) {
        rd.Fail(p + ".name", "channel " + Excerpt(m.channel_names[i]) + " is named twice");
      }
    }
  }
  const json& fld = rd.At(j, "field", "$");
  m.field_columns = rd.Strings(rd.At(fld, "columns", "$.field"), "$.field.columns");
  const std::string unit = rd.String(fld, "unit", "$.field");
  m.field_scale_to_nT = rd.Double(fld, "scale_to_nT", "$.field");
  m.field_unit = CheckFieldScale(rd, unit, m.field_scale_to_nT);
  const json& ref = rd.At(j, "reference", "$");
  m.reference_source = ParseEnum<ReferenceSource>(
      rd.String(ref, "source", "$.reference"), kReferenceSources, "$.reference.source", rd.source);
  m.reference_detail = rd.String(ref, "detail", "$.reference");
  m.reference_constant_nT = rd.Double(ref, "constant_nT", "$.reference");
  m.reference_model = rd.OptString(ref, "model");
  m.tle_file = rd.OptString(ref, "tle_file");
  m.tle_satellite = rd.OptString(ref, "tle_satellite");
  if (auto r = j.find("read"); r != j.end() && r->is_object()) {  // optional: older files lack it
    const json& rj = *r;
    m.time_column = rd.OptString(rj, "time_column");
    m.time_unit = rd.OptString(rj, "time_unit");
    m.time_offset = rd.OptString(rj, "time_offset");
    m.telemetry_time_column = rd.OptString(rj, "telemetry_time_column");
    m.position_units = rd.OptString(rj, "position_units");
    m.log_topic = rd.OptString(rj, "log_topic");
    if (auto li = rj.find("log_instance"); li != rj.end()) {
      if (!li->is_number_integer() || li->get<std::int64_t>() < -1 ||
          li->get<std::int64_t>() > 255) {
        rd.Fail("$.read.log_instance", "expected an instance 0..255, or -1 (not a flight log)");
      }
      m.log_instance = li->get<int>();
    }
    if (auto la = rj.find("log_as_logged"); la != rj.end()) {
      if (!la->is_boolean()) rd.Fail("$.read.log_as_logged", "expected true or false");
      m.log_as_logged = la->get<bool>();
    }
    if (auto g = rj.find("max_gap_s"); g != rj.end() && g->is_number()) {
      m.max_gap_s = g->get<double>();
    }
    if (auto pc = rj.find("position_columns"); pc != rj.end()) {
      m.position_columns = rd.Strings(*pc, "$.read.position_columns");
    }
    if (auto s = rj.find("skipped_lines"); s != rj.end()) {
      if (!s->is_array()) rd.Fail("$.read.skipped_lines", "expected an array of line numbers");
      for (const auto& l : *s) {
        if (!l.is_number_unsigned()) rd.Fail("$.read.skipped_lines", "expected line numbers");
        m.skipped_lines.push_back(l.get<std::size_t>());
      }
    }
    if (auto d = rj.find("duplicate_rows_dropped"); d != rj.end() && d->is_number_unsigned()) {
      m.duplicate_rows_dropped = d->get<std::size_t>();
    }
    if (auto s = rj.find("rows_sorted"); s != rj.end() && s->is_boolean()) {
      m.rows_sorted = s->get<bool>();
    }
  }
  if (auto st = j.find("staged"); st != j.end()) m.staged = StagedFromJson(rd, *st);
  const json& levels = rd.At(j, "levels", "$");
  if (!levels.is_array() || levels.empty()) rd.Fail("$.levels", "expected a non-empty array");
  int selected = -1;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const std::string p = "$.levels[" + std::to_string(i) + "]";
    f.levels.push_back(LevelFromJson(rd, levels[i], p, m.channel_names));
    const json& s = rd.At(levels[i], "selected", p);
    if (!s.is_boolean()) rd.Fail(p + ".selected", "expected true or false");
    if (s.get<bool>()) {
      if (selected >= 0) rd.Fail(p + ".selected", "more than one level is selected");
      selected = static_cast<int>(i);
    }
  }
  if (selected < 0) rd.Fail("$.levels", "no level is marked selected");
  f.selected = selected;
  std::string why;
  if (!f.Selected().model.IsValid(&why)) {
    rd.Fail("$.levels[" + std::to_string(selected) + "].parameters",
            "the selected level is not a valid sensor model: " + why);
  }
  const std::string sel = rd.String(j, "selected_level", "$");
  if (sel != EnumName(f.levels[static_cast<std::size_t>(selected)].level)) {
    rd.Fail("$.selected_level", "'" + sel + "' disagrees with the level marked selected");
  }
  if (auto b = j.find("bins"); b != j.end() && !b->is_null()) {
    f.bins = BinsFromJson(rd, *b, m.channel_names);
  }
  return f;
}

void WriteCalibrationJson(const CalibrationFile& file, const std::string& path) {
  const std::string text = CalibrationToJsonText(file);
  io::AtomicOutputFile out(path);
  out.Write(text);
  out.Commit();
}

CalibrationFile ReadCalibrationJson(const std::string& path) {
  const std::string source = path == "-" ? "<stdin>" : path;
  const std::string text = ReadFileBounded(path, kMaxJsonFileBytes, "calibration file");
  if (text.empty()) throw InputError("the calibration file is empty", source);
  return CalibrationFromJsonText(text, source);
}

}  // namespace magcal::workflow
