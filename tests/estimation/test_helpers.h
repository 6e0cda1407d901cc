#pragma once
// Shared helpers of the estimation tests: simulated passes with chosen truth, and the noise floor
// of the magnitude residual that a perfect calibration leaves (computed from the truth).
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"
#include "magcal/sim/simulator.h"

namespace magcal::testing_support {

/// N uniform random samples (raw within ±40,000 nT per axis, K channels in [0, 0.5], reference
/// in [15,000, 45,000] nT): no physical pass, for comparing sums and derivatives.
inline Dataset RandomData(Eigen::Index n, int k) {
  Dataset d;
  d.raw_nT = Eigen::Matrix3Xd::Random(3, n) * 40000.0;
  d.aux = (Eigen::MatrixXd::Random(k, n).array() + 1.0) * 0.25;
  for (int c = 0; c < k; ++c) d.aux_names.push_back("u" + std::to_string(c));
  d.ref_nT = (Eigen::VectorXd::Random(n).array() + 2.0) * 15000.0;
  return d;
}

/// A sensor model with every parameter away from nominal (scales ±5–11 %, angles 0.05–0.11 rad,
/// bias of thousands of nT, S of hundreds to thousands of nT per unit).
inline SensorModel SomeModel(int k) {
  SensorModel m = SensorModel::Identity(k);
  m.a = 1.05;
  m.b = 0.93;
  m.c = 1.11;
  m.rho = 0.05;
  m.phi = -0.08;
  m.lambda = 0.11;
  m.bias_nT = Eigen::Vector3d(3000.0, -2000.0, 1000.0);
  for (int c = 0; c < k; ++c)
    m.s_nT_per_unit.col(c) = Eigen::Vector3d(1000.0 * (c + 1), -700.0, 300.0 * c);
  return m;
}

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
