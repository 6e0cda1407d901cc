#include "magcal/sim/simulator.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/orbit/frames.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"

namespace magcal::sim {
namespace {

constexpr double kEarthRadiusKm = 6371.2;        // geomagnetic reference radius
constexpr double kEarthEquatorialKm = 6378.137;  // WGS84, for the eclipse cylinder
constexpr double kMuKm3S2 = 398600.4418;         // Earth's gravitational parameter

// The inertial frame of the simulation is TEME; ECEF follows from GMST (orbit module).
Eigen::Matrix3d EciToEcef(double unix_s) { return orbit::EcefFromTeme(JulianDateFromUnix(unix_s)); }

struct RigidBody {
  Eigen::Quaterniond q_inertial_from_body = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_body_rad_s = Eigen::Vector3d::Zero();
};

// One RK4 step of Euler's torque-free equations and the quaternion kinematics.
void Step(const Eigen::Vector3d& inertia, double dt, RigidBody* s) {
  auto omega_dot = [&](const Eigen::Vector3d& w) -> Eigen::Vector3d {
    const Eigen::Vector3d h = inertia.cwiseProduct(w);
    return (-w.cross(h)).cwiseQuotient(inertia);
  };
  auto q_dot = [](const Eigen::Quaterniond& q, const Eigen::Vector3d& w) -> Eigen::Vector4d {
    const Eigen::Quaterniond wq(0, w.x(), w.y(), w.z());
    return 0.5 * (q * wq).coeffs();
  };
  const Eigen::Vector3d w0 = s->omega_body_rad_s;
  const Eigen::Quaterniond q0 = s->q_inertial_from_body;
  auto add = [](const Eigen::Quaterniond& q, const Eigen::Vector4d& d, double h) {
    Eigen::Quaterniond r;
    r.coeffs() = q.coeffs() + h * d;
    return r;
  };
  const Eigen::Vector3d k1w = omega_dot(w0);
  const Eigen::Vector4d k1q = q_dot(q0, w0);
  const Eigen::Vector3d w1 = w0 + 0.5 * dt * k1w;
  const Eigen::Quaterniond q1 = add(q0, k1q, 0.5 * dt);
  const Eigen::Vector3d k2w = omega_dot(w1);
  const Eigen::Vector4d k2q = q_dot(q1, w1);
  const Eigen::Vector3d w2 = w0 + 0.5 * dt * k2w;
  const Eigen::Quaterniond q2 = add(q0, k2q, 0.5 * dt);
  const Eigen::Vector3d k3w = omega_dot(w2);
  const Eigen::Vector4d k3q = q_dot(q2, w2);
  const Eigen::Vector3d w3 = w0 + dt * k3w;
  const Eigen::Quaterniond q3 = add(q0, k3q, dt);
  const Eigen::Vector3d k4w = omega_dot(w3);
  const Eigen::Vector4d k4q = q_dot(q3, w3);
  s->omega_body_rad_s = w0 + dt / 6.0 * (k1w + 2 * k2w + 2 * k3w + k4w);
  s->q_inertial_from_body.coeffs() = q0.coeffs() + dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q);
  s->q_inertial_from_body.normalize();
}

}  // namespace

SensorModel PassConfig::DefaultTruth() {
  SensorModel m;
  m.a = 1.032;
  m.b = 0.968;
  m.c = 1.021;
  m.rho = 1.7 * kRadPerDeg;
  m.phi = -2.3 * kRadPerDeg;
  m.lambda = 2.6 * kRadPerDeg;
  m.bias_nT = Eigen::Vector3d(2400.0, -3100.0, 1800.0);
  m.s_nT_per_unit.resize(3, 4);
  // Columns: i_px, i_nx, i_py, i_ny (nT/A), 1–3 µT/A in size, mixed signs.
  m.s_nT_per_unit << 2100.0, -1400.0, 1200.0, -2800.0,  //
      -1700.0, 2500.0, 2900.0, 1100.0,                  //
      1300.0, -2200.0, -1600.0, 2400.0;
  return m;
}

// Usable: 1..20,000,000 samples (kept in memory, about 120 bytes each: 2.4 GB at the limit),
// times within the years 0000..9999 (the CSV writes them as ISO 8601), finite values, unique
// channel names of 1..64 characters without blanks, commas, quotes or control characters (what
// the CSV reader accepts).
namespace {
constexpr std::int64_t kMaxSimulatedSamples = 20'000'000;  // kept in memory, ~120 bytes each
}  // namespace

bool PassConfig::IsValid(std::string* why) const {
  auto fail = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (!(duration_s > 0 && std::isfinite(duration_s))) return fail("duration must be positive");
  if (!(rate_hz > 0 && std::isfinite(rate_hz))) return fail("rate must be positive");
  const double samples = std::floor(duration_s * rate_hz);
  if (!(samples >= 1)) return fail("duration x rate gives no sample");
  if (samples > static_cast<double>(kMaxSimulatedSamples)) {
    char count[32];
    std::snprintf(count, sizeof count, "%.4g", samples);
    return fail("duration x rate gives " + std::string(count) +
                " samples, more than the limit of " + std::to_string(kMaxSimulatedSamples) +
                " (about 120 bytes of memory each)");
  }
  // Times the CSV writes as ISO 8601 (four-digit years).
  if (!(start_unix_s >= -62167219200.0 && start_unix_s + duration_s < 253402300800.0)) {
    return fail("start and end must lie within the years 0000..9999");
  }
  for (double v :
       {inclination_deg, raan_deg, arg_latitude0_deg, panel_current_max_A, panel_current_noise_A}) {
    if (!std::isfinite(v)) return fail("orbit angles and panel currents must be finite");
  }
  if (!inertia_kg_m2.allFinite() || !body_rate0_deg_s.allFinite() || !sun_eci.allFinite()) {
    return fail("inertia, body rate and sun direction must be finite");
  }
  if (!(panel_current_noise_A >= 0)) return fail("the current noise must be >= 0");
  if (!std::isfinite(noise_nT) || !std::isfinite(quantization_nT)) {
    return fail("noise and quantization must be finite");
  }
  for (std::size_t i = 0; i < channel_names.size(); ++i) {
    const std::string& name = channel_names[i];
    if (name.empty() || name.size() > 64) return fail("channel names must have 1..64 characters");
    for (char c : name) {
      if (static_cast<unsigned char>(c) < 0x21 || c == 0x7f || c == ',' || c == '"') {
        return fail("channel names may not hold blanks, commas, quotes or control characters");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (channel_names[j] == name) return fail("channel name '" + name + "' is given twice");
    }
  }
  if (!(altitude_km > 100)) return fail("altitude must exceed 100 km");
  if (UsesTle() && (tle_line1.empty() || tle_line2.empty())) {
    return fail("a TLE needs both lines (or neither, for the circular orbit)");
  }
  if (field_model.empty()) return fail("no field model (igrf14, wmm2025, dipole or a file)");
  if (!(inertia_kg_m2.minCoeff() > 0)) return fail("inertia must be positive");
  if (!(sun_eci.norm() > 0)) return fail("sun direction must be non-zero");
  if (!(noise_nT >= 0 && quantization_nT >= 0)) return fail("noise and quantization must be >= 0");
  if (static_cast<int>(channel_names.size()) != truth.num_channels()) {
    return fail("truth has " + std::to_string(truth.num_channels()) + " channels but " +
                std::to_string(channel_names.size()) + " channel names are given");
  }
  if (!(std::isfinite(time_shift_s) && std::abs(time_shift_s) < 60.0)) {
    return fail("time shift must be finite and below 60 s");
  }
  if (!(temperature_swing_degC >= 0 && std::isfinite(temperature_swing_degC) &&
        std::isfinite(temperature_mean_degC) && temperature_period_s > 0 &&
        temperature_scale_per_degC.allFinite() && temperature_offset_nT_per_degC.allFinite())) {
    return fail("temperature swing must be >= 0 and period > 0, all temperature values finite");
  }
  if (temperature_swing_degC > 0 &&
      !(temperature_scale_per_degC.cwiseAbs().maxCoeff() * temperature_swing_degC < 0.5)) {
    return fail("temperature scale coefficients times the swing must stay below 0.5");
  }
  if (!(misalignment_deg.allFinite() && misalignment_deg.norm() < 90.0)) {
    return fail("misalignment must be finite and below 90 degrees");
  }
  if (!bias_drift_nT_per_day.allFinite()) return fail("the bias drift must be finite");
  if (truth.num_channels() != 4) {
    return fail("the panel model simulates exactly four channels (±x, ±y panels)");
  }
  std::string reason;
  if (!truth.IsValid(&reason)) return fail("truth: " + reason);
  return true;
}

Eigen::Vector3d DipoleFieldEcef(double /*unix_s*/, const Eigen::Vector3d& r_ecef_km) {
  // Dipole moment from IGRF-2010's degree-1 terms (g10 = -29496.6, g11 = -1586.4,
  // h11 = 4944.3 nT): B0 = sqrt(g10² + g11² + h11²), axis m = -(g11, h11, g10)/B0 in ECEF.
  const Eigen::Vector3d g(-1586.4, 4944.3, -29496.6);
  const double b0 = g.norm();
  const Eigen::Vector3d m = g / b0;  // points to the geomagnetic south pole (northern hemisphere)
  const double r = r_ecef_km.norm();
  const Eigen::Vector3d rhat = r_ecef_km / r;
  const double s = std::pow(kEarthRadiusKm / r, 3);
  return -b0 * s * (3.0 * m.dot(rhat) * rhat - m);
}

FieldFunction MakeFieldFunction(const std::string& field_model) {
  if (field_model == "dipole") return FieldFunction(DipoleFieldEcef);
  auto model = std::make_shared<const field::MagneticModel>(
      field::MagneticModel::BuiltinOrFile(field_model));
  return [model](double unix_s, const Eigen::Vector3d& r_ecef_km) {
    return model->FieldEcef(DecimalYearFromUnix(unix_s), r_ecef_km);
  };
}

OrbitFunction MakeTleOrbit(const std::string& line1, const std::string& line2) {
  auto sgp4 = std::make_shared<const orbit::Sgp4>(orbit::Tle::Parse(line1, line2));
  if (sgp4->init_status() != orbit::Sgp4Status::kOk) {
    throw InputError(std::string("TLE cannot be propagated: ") +
                     orbit::Sgp4StatusMessage(sgp4->init_status()));
  }
  return [sgp4](double unix_s) -> Eigen::Vector3d {
    const orbit::Sgp4Result r = sgp4->PropagateUnix(unix_s);
    if (!r.ok()) {
      throw InputError("SGP4 failed at " + FormatIso8601Utc(unix_s) + ": " +
                       orbit::Sgp4StatusMessage(r.status));
    }
    return EciToEcef(unix_s) * r.r_teme_km;
  };
}

namespace {

/// The pass's result before the samples: the truth (with the temperature channel's offset as its
/// last S column), the terms, and every per-sample array sized for `n` samples of `k` channels.
SimulatedPass AllocatePass(const PassConfig& config, Eigen::Index n, int k, bool with_temp) {
  const int k_panels = config.truth.num_channels();
  SimulatedPass out;
  out.truth = config.truth;
  if (with_temp) {
    out.truth.s_nT_per_unit.conservativeResize(3, k);
    out.truth.s_nT_per_unit.col(k_panels) = config.temperature_offset_nT_per_degC;
    out.temperature_scale_per_degC = config.temperature_scale_per_degC;
    out.temperature_reference_degC = config.temperature_mean_degC;
  }
  out.time_shift_s = config.time_shift_s;
  out.bias_drift_nT_per_day = config.bias_drift_nT_per_day;
  out.data.source = "simulated RAX-like pass (seed " + std::to_string(config.seed) + ")";
  out.data.time_s.resize(n);
  out.data.raw_nT.resize(3, n);
  out.data.aux.resize(k, n);
  out.data.aux_names = config.channel_names;
  if (with_temp) out.data.aux_names.push_back(config.temperature_channel_name);
  out.data.ref_nT.resize(n);
  out.b_sensor_nT.resize(3, n);
  out.b_body_nT.resize(3, n);
  out.b_teme_nT.resize(3, n);
  out.q_teme_from_body.resize(4, n);
  out.misalignment_rad = config.misalignment_deg * kRadPerDeg;
  out.r_ecef_km.resize(3, n);
  out.in_eclipse.assign(static_cast<std::size_t>(n), false);
  out.noise_floor_nT = std::sqrt(config.noise_nT * config.noise_nT +
                                 config.quantization_nT * config.quantization_nT / 12.0);
  return out;
}

/// The magnetometer's reading of the field b_sensor (nT, sensor axes) with the channels `u_mag`
/// it sees at time t: the truth model (with the temperature scale), the bias drift, white noise
/// (three draws of `noise`) and the quantization.
Eigen::Vector3d SensorReading(const PassConfig& config, const SensorModel& truth,
                              const Eigen::Vector3d& b_sensor, const Eigen::VectorXd& u_mag,
                              double t, bool with_temp, std::mt19937_64* rng,
                              std::normal_distribution<double>* noise) {
  const int k_panels = config.truth.num_channels();
  Eigen::Vector3d y;
  if (with_temp) {
    const Eigen::Vector3d scale =
        Eigen::Vector3d::Ones() +
        config.temperature_scale_per_degC * (u_mag[k_panels] - config.temperature_mean_degC);
    y = scale.asDiagonal() * (config.truth.ScaleSkew() * b_sensor) + truth.Offset(u_mag);
  } else {
    y = config.truth.Distort(b_sensor, u_mag);
  }
  y += config.bias_drift_nT_per_day * ((t - config.start_unix_s) / kSecondsPerDay);
  for (int r = 0; r < 3; ++r) {
    y[r] += config.noise_nT * (*noise)(*rng);
    if (config.quantization_nT > 0) {
      y[r] = config.quantization_nT * std::round(y[r] / config.quantization_nT);
    }
  }
  return y;
}

}  // namespace

SimulatedPass SimulatePass(const PassConfig& config, const FieldFunction& field,
                           const OrbitFunction& orbit) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError("simulation config: " + why);

  const Eigen::Index n = static_cast<Eigen::Index>(std::floor(config.duration_s * config.rate_hz));
  const double dt = 1.0 / config.rate_hz;
  const int k_panels = config.truth.num_channels();
  const bool with_temp = config.temperature_swing_degC > 0;
  const int k = k_panels + (with_temp ? 1 : 0);

  SimulatedPass out = AllocatePass(config, n, k, with_temp);
  const double mis_angle = out.misalignment_rad.norm();
  const Eigen::Matrix3d sensor_from_body =
      mis_angle > 0
          ? Eigen::AngleAxisd(mis_angle, out.misalignment_rad / mis_angle).toRotationMatrix()
          : Eigen::Matrix3d::Identity();

  const FieldFunction field_fn = field ? field : MakeFieldFunction(config.field_model);
  const bool use_tle = config.UsesTle();
  const OrbitFunction orbit_fn =
      orbit ? orbit
            : (use_tle ? MakeTleOrbit(config.tle_line1, config.tle_line2) : OrbitFunction());
  const double r_orbit = kEarthEquatorialKm + config.altitude_km;
  const double mean_motion = std::sqrt(kMuKm3S2 / (r_orbit * r_orbit * r_orbit));
  const Eigen::Matrix3d orbit_plane =
      (Eigen::AngleAxisd(config.raan_deg * kRadPerDeg, Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(config.inclination_deg * kRadPerDeg, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  auto position_ecef = [&](double t) -> Eigen::Vector3d {
    if (orbit_fn) return orbit_fn(t);
    const double u =
        config.arg_latitude0_deg * kRadPerDeg + mean_motion * (t - config.start_unix_s);
    const Eigen::Vector3d r_eci =
        orbit_plane * Eigen::Vector3d(std::cos(u), std::sin(u), 0.0) * r_orbit;
    return EciToEcef(t) * r_eci;
  };

  std::mt19937_64 rng(config.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Vector3d sun_eci = config.sun_eci.normalized();
  const Eigen::Vector3d panel_normals[4] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                            Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()};

  RigidBody body;
  body.omega_body_rad_s = config.body_rate0_deg_s * kRadPerDeg;
  constexpr int kSubsteps = 10;
  Eigen::VectorXd u(k), u_mag(k);
  auto clean_currents = [&](const RigidBody& b, double t, double* cur) {
    const Eigen::Matrix3d ecef_from_eci = EciToEcef(t);
    const Eigen::Vector3d r_eci = ecef_from_eci.transpose() * position_ecef(t);
    const double along = r_eci.dot(sun_eci);
    const bool eclipse = along < 0 && (r_eci - along * sun_eci).norm() < kEarthEquatorialKm;
    const Eigen::Vector3d sun_body =
        b.q_inertial_from_body.toRotationMatrix().transpose() * sun_eci;
    for (int ch = 0; ch < k_panels; ++ch) {
      cur[ch] = eclipse
                    ? 0.0
                    : config.panel_current_max_A * std::max(0.0, panel_normals[ch].dot(sun_body));
    }
  };
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = config.start_unix_s + static_cast<double>(i) * dt;
    if (i > 0) {
      for (int s = 0; s < kSubsteps; ++s) Step(config.inertia_kg_m2, dt / kSubsteps, &body);
    }
    const Eigen::Vector3d r_ecef = position_ecef(t);
    const Eigen::Matrix3d ecef_from_eci = EciToEcef(t);
    const Eigen::Vector3d r_eci = ecef_from_eci.transpose() * r_ecef;
    const Eigen::Vector3d b_eci = ecef_from_eci.transpose() * field_fn(t, r_ecef);
    const Eigen::Matrix3d body_from_eci = body.q_inertial_from_body.toRotationMatrix().transpose();
    const Eigen::Vector3d b_body = body_from_eci * b_eci;
    const Eigen::Vector3d b_sensor = sensor_from_body * b_body;

    // Cylindrical shadow: behind the Earth and within its radius of the Earth–Sun line.
    const double along = r_eci.dot(sun_eci);
    const bool eclipse = along < 0 && (r_eci - along * sun_eci).norm() < kEarthEquatorialKm;
    const Eigen::Vector3d sun_body = body_from_eci * sun_eci;
    for (int ch = 0; ch < k_panels; ++ch) {
      const double cosine = eclipse ? 0.0 : std::max(0.0, panel_normals[ch].dot(sun_body));
      const double current =
          config.panel_current_max_A * cosine + config.panel_current_noise_A * noise(rng);
      u[ch] = std::max(0.0, current);
    }

    auto temperature = [&](double at_s) {
      return config.temperature_mean_degC +
             0.5 * config.temperature_swing_degC *
                 std::sin(2 * kPi * (at_s - config.start_unix_s) / config.temperature_period_s);
    };
    if (with_temp) u[k_panels] = temperature(t);
    // What the magnetometer sees: the currents of t − τ (the body propagated back by τ).
    u_mag = u;
    if (config.time_shift_s != 0.0) {
      RigidBody back = body;
      const int steps =
          std::max(1, static_cast<int>(std::ceil(std::abs(config.time_shift_s) / 0.05)));
      for (int s = 0; s < steps; ++s)
        Step(config.inertia_kg_m2, -config.time_shift_s / steps, &back);
      clean_currents(back, t - config.time_shift_s, u_mag.data());
      if (with_temp) u_mag[k_panels] = temperature(t - config.time_shift_s);
    }
    const Eigen::Vector3d y =
        SensorReading(config, out.truth, b_sensor, u_mag, t, with_temp, &rng, &noise);
    out.data.time_s[i] = t;
    out.data.raw_nT.col(i) = y;
    out.data.aux.col(i) = u;
    out.data.ref_nT[i] = b_body.norm();
    out.b_sensor_nT.col(i) = b_sensor;
    out.b_body_nT.col(i) = b_body;
    out.b_teme_nT.col(i) = b_eci;
    const Eigen::Quaterniond& q = body.q_inertial_from_body;
    out.q_teme_from_body.col(i) << q.w(), q.x(), q.y(), q.z();
    out.r_ecef_km.col(i) = r_ecef;
    out.in_eclipse[static_cast<std::size_t>(i)] = eclipse;
  }
  return out;
}

}  // namespace magcal::sim
