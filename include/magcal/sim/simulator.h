#pragma once
// A RAX-like pass simulated with known truth (Springmann & Cutler 2012 describe the real one):
// a small satellite tumbling with nutation in a low orbit, four body-mounted solar panels on the
// ±x and ±y faces whose currents follow the sun and drop to zero in eclipse, and a magnetometer
// with scale, non-orthogonality, hard-iron bias and a panel-current-induced bias, white noise and
// quantisation.
//
// By default the satellite flies an SGP4 orbit from a RAX-like TLE through IGRF-14. The orbit and
// the field are pluggable: a circular orbit (no TLE), a tilted dipole ("dipole"), any built-in or
// file-loaded model, or caller-supplied functions. The inertial frame is TEME; the Earth turns
// with GMST (IAU-82), as in the orbit module.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"

namespace magcal::sim {

/// Earth's field at a position and time: ECEF position (km), Unix UTC time (s) -> B in ECEF (nT).
using FieldFunction =
    std::function<Eigen::Vector3d(double unix_s, const Eigen::Vector3d& r_ecef_km)>;
/// Spacecraft position at a Unix UTC time (s) -> ECEF position (km).
using OrbitFunction = std::function<Eigen::Vector3d(double unix_s)>;

/// Everything the simulation depends on. Defaults describe a RAX-like pass; every field may be
/// overridden. Units are in the names.
struct PassConfig {
  std::uint64_t seed = 1;              ///< random seed (noise, current noise)
  double start_unix_s = 1291161600.0;  ///< 2010-12-01T00:00:00Z, RAX-1's first weeks
  double duration_s = 9000.0;          ///< about 1.5 orbits at 650 km
  double rate_hz = 1.0;                ///< sample rate

  /// Orbit: a TLE (two lines) propagated with SGP4. Both empty: the circular orbit below.
  /// The default is a synthetic RAX-like element set (catalogue number 99999, epoch
  /// 2010-12-01: 72° inclination, about 650–720 km, period about 98.5 min).
  std::string tle_line1 = "1 99999U 10062X   10335.00000000  .00000100  00000-0  20000-4 0  9993";
  std::string tle_line2 = "2 99999  71.9900  30.0000 0050000  90.0000   0.0000 14.62600000    10";
  /// Field: "igrf14", "wmm2025", a coefficient file path (see field::MagneticModel), or
  /// "dipole" (DipoleFieldEcef).
  std::string field_model = "igrf14";

  // Circular orbit (used when both TLE lines are empty and no OrbitFunction is given). The
  // radius is the WGS84 equatorial radius plus the altitude; the node and the argument of
  // latitude are measured in the inertial (TEME) frame at start_unix_s.
  double altitude_km = 650.0;
  double inclination_deg = 72.0;
  double raan_deg = 30.0;
  double arg_latitude0_deg = 0.0;

  // Attitude: torque-free rigid body, so a non-principal spin nutates.
  Eigen::Vector3d inertia_kg_m2 = Eigen::Vector3d(0.035, 0.040, 0.015);
  Eigen::Vector3d body_rate0_deg_s = Eigen::Vector3d(2.0, -1.5, 5.0);

  // Sun and panels. The sun direction is fixed in the inertial frame over a pass.
  Eigen::Vector3d sun_eci = Eigen::Vector3d(0.6, 0.7, 0.39);  ///< normalised before use
  double panel_current_max_A = 0.5;  ///< current of a panel facing the sun squarely
  double panel_current_noise_A = 0.002;
  std::vector<std::string> channel_names = {"i_px", "i_nx", "i_py", "i_ny"};

  // Sensor.
  SensorModel truth = DefaultTruth();
  double noise_nT = 60.0;          ///< white noise, 1σ per axis
  double quantization_nT = 128.0;  ///< output resolution (0 for none)

  // Model terms beyond the sensor model (off by default; see docs/estimation.md).
  /// Time shift τ (s): the magnetometer sees the panel currents of t − τ while the telemetry
  /// records those of t (a late magnetometer time stamp for τ > 0).
  double time_shift_s = 0.0;
  /// Temperature channel: with a swing > 0 a fifth channel `temperature_channel_name` is added,
  /// θ(t) = mean + (swing/2)·sin(2π(t − start)/period) (°C), the scale factors follow
  /// T(θ) = (I + diag(k)(θ − mean))·T and the offset gains S_θ·θ.
  double temperature_swing_degC = 0.0;
  double temperature_mean_degC = 20.0;
  double temperature_period_s = 5900.0;                                      ///< about one orbit
  Eigen::Vector3d temperature_scale_per_degC = Eigen::Vector3d::Zero();      ///< k (1/°C)
  Eigen::Vector3d temperature_offset_nT_per_degC = Eigen::Vector3d::Zero();  ///< S_θ (nT/°C)
  std::string temperature_channel_name = "temp_degC";
  /// Misalignment of the magnetometer axes to the body (attitude) axes: rotation vector (deg) of
  /// R_sensor_from_body = exp([θ]×); the sensor sees B_sensor = R_sensor_from_body·B_body.
  /// Magnitudes cannot see it; the attitude-aided vector fit recovers it.
  Eigen::Vector3d misalignment_deg = Eigen::Vector3d::Zero();
  /// Slow linear drift of the bias (nT/day): bias(t) = truth.bias_nT + drift·(t − start)/86400.
  Eigen::Vector3d bias_drift_nT_per_day = Eigen::Vector3d::Zero();

  /// A RAX-like sensor: scales within ±5 %, angles within ±3°, bias of a few µT, S of 1–3 µT/A.
  static SensorModel DefaultTruth();

  /// True if the orbit is the TLE's (either line non-empty), false for the circular orbit.
  bool UsesTle() const { return !tle_line1.empty() || !tle_line2.empty(); }

  /// True if usable (1..2e7 samples, finite, unique plain names; see .cpp), else the reason.
  bool IsValid(std::string* why = nullptr) const;
};

/// The simulated data and its truth.
struct SimulatedPass {
  Dataset data;               ///< raw field, panel currents, time, ref_nT = |B| (the truth)
  SensorModel truth;          ///< the sensor model used (with S_θ as its last column when
                              ///< a temperature channel is simulated)
  double time_shift_s = 0.0;  ///< the simulated τ (s)
  Eigen::Vector3d temperature_scale_per_degC = Eigen::Vector3d::Zero();  ///< simulated k
  double temperature_reference_degC = 0.0;  ///< θ₀ of k (the swing's mean), °C
  /// The simulated bias drift (nT/day) from truth.bias_nT at the start (PassConfig).
  Eigen::Vector3d bias_drift_nT_per_day = Eigen::Vector3d::Zero();
  Eigen::Matrix3Xd b_sensor_nT;             ///< 3×N true field in the sensor frame
  Eigen::Matrix3Xd b_body_nT;               ///< 3×N true field in the body (attitude) frame
  Eigen::Matrix3Xd b_teme_nT;               ///< 3×N true field in TEME (the inertial frame)
  /// 4×N attitude q_teme_from_body (w, x, y, z; Hamilton, v_teme = q v_body q*).
  Eigen::Matrix4Xd q_teme_from_body;
  Eigen::Vector3d misalignment_rad = Eigen::Vector3d::Zero();  ///< the simulated θ (rad)
  Eigen::Matrix3Xd r_ecef_km;               ///< 3×N positions
  std::vector<bool> in_eclipse;             ///< N flags
  /// Per-axis noise floor of the magnitude residual, sqrt(noise² + quantization²/12) (nT).
  double noise_floor_nT = 0.0;
};

/// Centred tilted dipole close to IGRF 2010's (|B| about 22–45 µT at 650 km): B in ECEF (nT).
Eigen::Vector3d DipoleFieldEcef(double unix_s, const Eigen::Vector3d& r_ecef_km);

/// B in ECEF (nT) from the model named as PassConfig::field_model names it.
FieldFunction MakeFieldFunction(const std::string& field_model);
/// ECEF position (km) from SGP4 on a TLE (throws InputError on a bad TLE, and at a time where
/// propagation fails).
OrbitFunction MakeTleOrbit(const std::string& line1, const std::string& line2);

/// Simulates a pass. `field` and `orbit` override the config's field_model and TLE when given.
/// Throws InputError if the config is not valid.
SimulatedPass SimulatePass(const PassConfig& config, const FieldFunction& field = {},
                           const OrbitFunction& orbit = {});

}  // namespace magcal::sim
