#pragma once
// Generators of data shaped like real users' files, for the real-data tests: a drone or a
// ground rig at one place (|B| from IGRF there), random orientations, currents that vary (or
// stay nearly constant), written with the column names, units and time bases that ground
// software and autopilot logs use. The truth is a known SensorModel.

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "magcal/core/sensor_model.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"

namespace magcal::testing {

/// One place and time, and how the recording is made.
struct RigConfig {
  double lat_deg = 47.4;   ///< Zürich-like mid latitude
  double lon_deg = 8.5;
  double alt_m = 450.0;    ///< a drone's GPS altitude
  double start_unix_s = 1735689600.0;  ///< 2025-01-01T00:00:00Z
  int samples = 1500;
  double rate_hz = 10.0;
  double noise_nT = 20.0;
  /// Currents (A) per channel: u_k(t) = mean + swing * |sin(...)| + noise.
  std::vector<std::string> channels = {"i_bat"};
  double current_mean_A = 12.0;
  double current_swing_A = 15.0;  ///< 0 with current_noise_A small: a nearly constant current
  double current_noise_A = 0.05;
  std::uint64_t seed = 7;
};

/// The truth used unless a test sets its own: a drone-like soft iron (scale 1.06) and a large
/// hard iron and current term.
inline SensorModel DroneTruth(int channels = 1) {
  SensorModel m;
  m.a = 1.06;
  m.b = 0.97;
  m.c = 1.03;
  m.rho = 0.01;
  m.phi = -0.008;
  m.lambda = 0.012;
  m.bias_nT = Eigen::Vector3d(3000, -1800, 2500);
  m.s_nT_per_unit = Eigen::Matrix3Xd(3, channels);
  for (int k = 0; k < channels; ++k) {
    m.s_nT_per_unit.col(k) = Eigen::Vector3d(35.0, -22.0, 48.0) * (1.0 + 0.3 * k);
  }
  return m;
}

/// The samples of a rig: time (Unix s), raw field (nT), currents (A), |B| (nT) at the place.
struct RigData {
  std::vector<double> unix_s;
  Eigen::Matrix3Xd raw_nT;
  Eigen::MatrixXd current_A;
  double field_nT = 0.0;
};

inline RigData MakeRig(const RigConfig& c, const SensorModel& truth) {
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  const field::MagneticModel igrf = field::MagneticModel::BuiltinOrFile("igrf");
  const double year = DecimalYearFromUnix(c.start_unix_s);
  const field::FieldElements e =
      igrf.Evaluate(year, {c.lat_deg * kDeg, c.lon_deg * kDeg, c.alt_m / 1000.0});
  const Eigen::Vector3d b_ned(e.x_nT, e.y_nT, e.z_nT);
  RigData d;
  d.field_nT = b_ned.norm();
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const int k = static_cast<int>(c.channels.size());
  d.raw_nT.resize(3, c.samples);
  d.current_A.resize(k, c.samples);
  for (int i = 0; i < c.samples; ++i) {
    d.unix_s.push_back(c.start_unix_s + i / c.rate_hz);
    Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    const Eigen::Vector3d b_body = q.toRotationMatrix().transpose() * b_ned;
    Eigen::VectorXd u(k);
    for (int j = 0; j < k; ++j) {
      u[j] = c.current_mean_A + c.current_swing_A * std::abs(std::sin(0.013 * i + 0.7 * j)) +
             c.current_noise_A * g(rng);
    }
    d.current_A.col(i) = u;
    d.raw_nT.col(i) = truth.Distort(b_body, u) +
                      c.noise_nT * Eigen::Vector3d(g(rng), g(rng), g(rng));
  }
  return d;
}

/// Shortest text that reads back as the same double.
inline std::string Num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

/// A CSV: `header` then one line per sample from `row(i)`.
inline std::string Csv(const std::string& header, int n, const std::function<std::string(int)>& row) {
  std::string s = header + "\n";
  for (int i = 0; i < n; ++i) s += row(i) + "\n";
  return s;
}

}  // namespace magcal::testing
