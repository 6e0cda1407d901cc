#pragma once
// Shared helpers of the estimation tests: simulated passes with chosen truth, and the noise floor
// of the magnitude residual that a perfect calibration leaves (computed from the truth).
#include <Eigen/Core>
#include <cmath>

#include "magcal/core/sensor_model.h"
#include "magcal/sim/simulator.h"

namespace magcal::testing_support {

/// RMS of the magnitude residual a perfect calibration leaves: the raw noise ε (per-axis σ =
/// pass.noise_floor_nT) maps to r ≈ nᵀAε, whose RMS over the pass is σ·sqrt(mean |Aᵀn|²).
inline double ExpectedFloor(const sim::SimulatedPass& pass) {
  const Eigen::Matrix3d a = pass.truth.Correction();
  double s = 0.0;
  for (Eigen::Index i = 0; i < pass.b_sensor_nT.cols(); ++i) {
    const Eigen::Vector3d n = pass.b_sensor_nT.col(i).normalized();
    s += (a.transpose() * n).squaredNorm();
  }
  return pass.noise_floor_nT * std::sqrt(s / static_cast<double>(pass.b_sensor_nT.cols()));
}

/// RMS over samples and axes of model.Correct(raw) − true sensor-frame field (nT).
inline double VectorRmsError(const SensorModel& model, const sim::SimulatedPass& pass) {
  double s = 0.0;
  const Dataset& d = pass.data;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const Eigen::VectorXd u = d.aux.col(i);
    s += (model.Correct(d.raw_nT.col(i), u) - pass.b_sensor_nT.col(i)).squaredNorm();
  }
  return std::sqrt(s / (3.0 * static_cast<double>(d.size())));
}

/// Constant field in ECEF (nT): ground data, |B| = 48,500 nT.
inline Eigen::Vector3d GroundField(double, const Eigen::Vector3d&) {
  return Eigen::Vector3d(19000.0, -1500.0, 44600.0).normalized() * 48500.0;
}

}  // namespace magcal::testing_support
