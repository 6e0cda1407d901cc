#include "magcal/workflow/simulate/pass_config_json.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"
#include "magcal/io/bounded_json.h"

namespace magcal::workflow {
namespace {

using nlohmann::json;

json Vec3(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

double Number(const json& j, const std::string& key, const std::string& source) {
  if (!j.is_number()) throw InputError("'" + key + "': expected a number", source);
  return j.get<double>();
}

Eigen::Vector3d Vector3(const json& j, const std::string& key, const std::string& source) {
  if (!j.is_array() || j.size() != 3) {
    throw InputError("'" + key + "': expected an array of three numbers", source);
  }
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = Number(j[static_cast<std::size_t>(i)], key, source);
  return v;
}

json TruthToJson(const SensorModel& m, const std::vector<std::string>& channels) {
  json t;
  t["a"] = m.a;
  t["b"] = m.b;
  t["c"] = m.c;
  t["rho_rad"] = m.rho;
  t["phi_rad"] = m.phi;
  t["lambda_rad"] = m.lambda;
  t["bias_nT"] = Vec3(m.bias_nT);
  json s = json::object();
  for (int k = 0; k < m.num_channels(); ++k) {
    const std::string name = static_cast<std::size_t>(k) < channels.size()
                                 ? channels[static_cast<std::size_t>(k)]
                                 : "u" + std::to_string(k);
    s[name] = Vec3(m.s_nT_per_unit.col(k));
  }
  t["s_nT_per_unit"] = s;
  return t;
}

}  // namespace

std::string PassConfigToJsonText(const sim::PassConfig& c) {
  json j;
  j["seed"] = c.seed;
  j["start_unix_s"] = c.start_unix_s;
  j["duration_s"] = c.duration_s;
  j["rate_hz"] = c.rate_hz;
  j["field_model"] = c.field_model;
  // The orbit in use, and only it: the TLE, or the circular orbit's elements with empty TLE lines.
  j["tle_line1"] = c.tle_line1;
  j["tle_line2"] = c.tle_line2;
  if (!c.UsesTle()) {
    j["altitude_km"] = c.altitude_km;
    j["inclination_deg"] = c.inclination_deg;
    j["raan_deg"] = c.raan_deg;
    j["arg_latitude0_deg"] = c.arg_latitude0_deg;
  }
  j["inertia_kg_m2"] = Vec3(c.inertia_kg_m2);
  j["body_rate0_deg_s"] = Vec3(c.body_rate0_deg_s);
  j["sun_eci"] = Vec3(c.sun_eci);
  j["panel_current_max_A"] = c.panel_current_max_A;
  j["panel_current_noise_A"] = c.panel_current_noise_A;
  j["channel_names"] = c.channel_names;
  j["noise_nT"] = c.noise_nT;
  j["quantization_nT"] = c.quantization_nT;
  j["truth"] = TruthToJson(c.truth, c.channel_names);
  // Model terms and the misalignment (zero: off).
  j["time_shift_s"] = c.time_shift_s;
  j["temperature_swing_degC"] = c.temperature_swing_degC;
  j["temperature_mean_degC"] = c.temperature_mean_degC;
  j["temperature_period_s"] = c.temperature_period_s;
  j["temperature_scale_per_degC"] = Vec3(c.temperature_scale_per_degC);
  j["temperature_offset_nT_per_degC"] = Vec3(c.temperature_offset_nT_per_degC);
  j["temperature_channel_name"] = c.temperature_channel_name;
  j["misalignment_deg"] = Vec3(c.misalignment_deg);
  return j.dump(2) + "\n";
}

namespace {

std::string StringValue(const json& v, const std::string& key, const std::string& source) {
  if (!v.is_string()) throw InputError("'" + key + "': expected a string", source);
  return v.get<std::string>();
}

/// Reads the top-level setting `k` = `v` into `c` (a key of the circular orbit into
/// `circular_key`, a TLE line sets `tle_given`); false for a key it does not know.
bool ReadSetting(const std::string& k, const json& v, const std::string& source, sim::PassConfig* c,
                 std::string* circular_key, bool* tle_given) {
  if (k == "seed") {
    if (!v.is_number_unsigned())
      throw InputError("'seed': expected a non-negative integer", source);
    c->seed = v.get<std::uint64_t>();
  } else if (k == "start_unix_s") {
    c->start_unix_s = Number(v, k, source);
  } else if (k == "duration_s") {
    c->duration_s = Number(v, k, source);
  } else if (k == "rate_hz") {
    c->rate_hz = Number(v, k, source);
  } else if (k == "field_model") {
    c->field_model = StringValue(v, k, source);
  } else if (k == "tle_line1") {
    c->tle_line1 = StringValue(v, k, source);
    *tle_given = true;
  } else if (k == "tle_line2") {
    c->tle_line2 = StringValue(v, k, source);
    *tle_given = true;
  } else if (k == "altitude_km") {
    c->altitude_km = Number(v, k, source);
    *circular_key = k;
  } else if (k == "inclination_deg") {
    c->inclination_deg = Number(v, k, source);
    *circular_key = k;
  } else if (k == "raan_deg") {
    c->raan_deg = Number(v, k, source);
    *circular_key = k;
  } else if (k == "arg_latitude0_deg") {
    c->arg_latitude0_deg = Number(v, k, source);
    *circular_key = k;
  } else if (k == "inertia_kg_m2") {
    c->inertia_kg_m2 = Vector3(v, k, source);
  } else if (k == "body_rate0_deg_s") {
    c->body_rate0_deg_s = Vector3(v, k, source);
  } else if (k == "sun_eci") {
    c->sun_eci = Vector3(v, k, source);
  } else if (k == "panel_current_max_A") {
    c->panel_current_max_A = Number(v, k, source);
  } else if (k == "panel_current_noise_A") {
    c->panel_current_noise_A = Number(v, k, source);
  } else if (k == "channel_names") {
    if (!v.is_array()) throw InputError("'channel_names': expected an array of strings", source);
    c->channel_names.clear();
    for (const auto& n : v) {
      if (!n.is_string()) throw InputError("'channel_names': expected strings", source);
      c->channel_names.push_back(n.get<std::string>());
    }
  } else if (k == "noise_nT") {
    c->noise_nT = Number(v, k, source);
  } else if (k == "quantization_nT") {
    c->quantization_nT = Number(v, k, source);
  } else if (k == "time_shift_s") {
    c->time_shift_s = Number(v, k, source);
  } else if (k == "temperature_swing_degC") {
    c->temperature_swing_degC = Number(v, k, source);
  } else if (k == "temperature_mean_degC") {
    c->temperature_mean_degC = Number(v, k, source);
  } else if (k == "temperature_period_s") {
    c->temperature_period_s = Number(v, k, source);
  } else if (k == "temperature_scale_per_degC") {
    c->temperature_scale_per_degC = Vector3(v, k, source);
  } else if (k == "temperature_offset_nT_per_degC") {
    c->temperature_offset_nT_per_degC = Vector3(v, k, source);
  } else if (k == "temperature_channel_name") {
    c->temperature_channel_name = StringValue(v, k, source);
  } else if (k == "misalignment_deg") {
    c->misalignment_deg = Vector3(v, k, source);
  } else {
    return false;
  }
  return true;
}

/// The truth object `t` over `c`'s truth model (channels mapped by c.channel_names).
SensorModel ReadTruth(const json& t, const sim::PassConfig& c, const std::string& source) {
  SensorModel m = c.truth;
  for (auto it = t.begin(); it != t.end(); ++it) {
    const std::string k = "truth." + it.key();
    const json& v = it.value();
    if (it.key() == "a")
      m.a = Number(v, k, source);
    else if (it.key() == "b")
      m.b = Number(v, k, source);
    else if (it.key() == "c")
      m.c = Number(v, k, source);
    else if (it.key() == "rho_rad")
      m.rho = Number(v, k, source);
    else if (it.key() == "phi_rad")
      m.phi = Number(v, k, source);
    else if (it.key() == "lambda_rad")
      m.lambda = Number(v, k, source);
    else if (it.key() == "bias_nT")
      m.bias_nT = Vector3(v, k, source);
    else if (it.key() == "s_nT_per_unit") {
      if (!v.is_object()) throw InputError("'" + k + "': expected {channel: [x,y,z]}", source);
      m.s_nT_per_unit.setZero(3, static_cast<Eigen::Index>(c.channel_names.size()));
      std::set<std::string> seen;
      for (auto s = v.begin(); s != v.end(); ++s) {
        Eigen::Index col = -1;
        for (std::size_t i = 0; i < c.channel_names.size(); ++i) {
          if (c.channel_names[i] == s.key()) col = static_cast<Eigen::Index>(i);
        }
        if (col < 0) {
          throw InputError("'" + k + "." + s.key() + "': not one of channel_names", source);
        }
        m.s_nT_per_unit.col(col) = Vector3(s.value(), k + "." + s.key(), source);
        seen.insert(s.key());
      }
    } else {
      throw InputError("unknown key '" + k + "'", source);
    }
  }
  return m;
}

}  // namespace

sim::PassConfig PassConfigFromJsonText(std::string_view text, const std::string& source,
                                       const sim::PassConfig& base) {
  const json j = io::ParseJsonBounded(text, source);
  if (!j.is_object()) throw InputError("expected a JSON object of simulation settings", source);
  sim::PassConfig c = base;
  std::string circular_key;  // a key of the circular orbit, if any was given
  bool tle_given = false;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (!ReadSetting(k, it.value(), source, &c, &circular_key, &tle_given) && k != "truth") {
      throw InputError("unknown key '" + k + "' (see `magcal simulate --print-config`)", source);
    }
  }
  // The circular orbit's keys select it; beside a TLE they would be ignored, so that is refused.
  if (!circular_key.empty()) {
    if (tle_given && c.UsesTle()) {
      throw InputError("'" + circular_key +
                           "' describes the circular orbit, which a TLE replaces: set tle_line1 "
                           "and tle_line2 to \"\" for the circular orbit, or drop '" +
                           circular_key + "'",
                       source);
    }
    c.tle_line1.clear();
    c.tle_line2.clear();
  }
  if (j.contains("truth")) {
    const json& t = j["truth"];
    if (!t.is_object()) throw InputError("'truth': expected an object", source);
    c.truth = ReadTruth(t, c, source);
  }
  if (c.truth.num_channels() != static_cast<int>(c.channel_names.size())) {
    throw InputError("the truth has " + std::to_string(c.truth.num_channels()) +
                         " S columns but there are " + std::to_string(c.channel_names.size()) +
                         " channel_names: give truth.s_nT_per_unit for the channels",
                     source);
  }
  return c;
}

sim::PassConfig ReadPassConfigJson(const std::string& path, const sim::PassConfig& base) {
  const std::string source = path == "-" ? "<stdin>" : path;
  const std::string text = ReadFileBounded(path, kMaxJsonFileBytes, "simulation config");
  if (text.empty()) throw InputError("the simulation config is empty", source);
  return PassConfigFromJsonText(text, source, base);
}

}  // namespace magcal::workflow
