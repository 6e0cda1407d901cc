// The alignment object of a calibration level (see alignment_json.h, docs/json-schema.md).
#include "file/alignment_json.h"

#include <cmath>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"

namespace magcal::workflow::detail {
namespace {

using json = nlohmann::ordered_json;

json Vec3(const Eigen::Vector3d& v) { return json::array({v[0], v[1], v[2]}); }

Eigen::Vector3d ReadVec3(const json& j, const std::string& key, const std::string& path,
                         const std::string& source) {
  auto it = j.find(key);
  if (it == j.end() || !it->is_array() || it->size() != 3) {
    throw InputError(path + "." + key + ": expected 3 numbers", source);
  }
  Eigen::Vector3d v;
  for (int a = 0; a < 3; ++a) {
    const json& e = (*it)[static_cast<std::size_t>(a)];
    if (!e.is_number() || !std::isfinite(e.get<double>())) {
      throw InputError(path + "." + key + ": expected finite numbers", source);
    }
    v[a] = e.get<double>();
  }
  return v;
}

double ReadNumber(const json& j, const std::string& key, const std::string& path,
                  const std::string& source) {
  auto it = j.find(key);
  if (it == j.end()) return 0.0;
  if (it->is_null()) return std::nan("");
  if (!it->is_number()) throw InputError(path + "." + key + ": expected a number", source);
  return it->get<double>();
}

std::string ReadString(const json& j, const std::string& key) {
  auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
}

}  // namespace

json AlignmentToJson(const Alignment& a) {
  const Eigen::Matrix3d r = a.SensorFromBody();
  json m = json::array();
  for (int i = 0; i < 3; ++i) m.push_back(json::array({r(i, 0), r(i, 1), r(i, 2)}));
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"rotation_vector_rad", Vec3(a.rotation_rad)},
          {"rotation_sigma_rad", Vec3(a.rotation_sigma_rad)},
          {"rotation_vector_deg", Vec3(a.rotation_rad * kDegPerRad)},
          {"sensor_from_body", m},
          {"reference_frame", a.reference_frame},
          {"attitude_convention", a.attitude_convention},
          {"vector_rmse_nT", num(a.vector_rmse_nT)},
          {"vector_rmse_start_nT", num(a.vector_rmse_start_nT)},
          {"convention",
           "sensor_from_body = exp([rotation_vector_rad]x); raw_nT = T * sensor_from_body * "
           "B_body_nT + offset; B_body_nT = sensor_from_body^T * a_matrix * (raw_nT - offset_nT "
           "- s_nT_per_unit * u)"}};
}

Alignment AlignmentFromJson(const json& j, const std::string& path, const std::string& source) {
  if (!j.is_object()) throw InputError(path + ": expected an object", source);
  Alignment a;
  a.estimated = true;
  a.rotation_rad = ReadVec3(j, "rotation_vector_rad", path, source);
  a.rotation_sigma_rad = ReadVec3(j, "rotation_sigma_rad", path, source);
  if (!(a.rotation_rad.norm() < kPi)) {
    throw InputError(path + ".rotation_vector_rad: a rotation angle must be below pi", source);
  }
  a.reference_frame = ReadString(j, "reference_frame");
  a.attitude_convention = ReadString(j, "attitude_convention");
  a.vector_rmse_nT = ReadNumber(j, "vector_rmse_nT", path, source);
  a.vector_rmse_start_nT = ReadNumber(j, "vector_rmse_start_nT", path, source);
  return a;
}

}  // namespace magcal::workflow::detail
