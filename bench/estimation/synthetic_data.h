#pragma once
// Fast synthetic calibration data for benchmarks at any N and K (the simulator integrates an
// orbit and attitude, too slow for 10⁷ samples): the field direction follows a smooth tumble,
// |B| varies between 22 and 45 µT along a mock orbit, the K channel values are panel-like
// currents (0–0.5 A, zero in a mock eclipse), and the sensor has DefaultTruth-like errors with
// 60 nT noise and 128 nT quantisation. Deterministic for a given seed.
#include <Eigen/Core>
#include <cmath>
#include <random>
#include <string>

#include "magcal/core/dataset.h"
#include "magcal/core/sensor_model.h"

namespace magcal::bench {

inline SensorModel SyntheticTruth(int k) {
  SensorModel m;
  m.a = 1.032;
  m.b = 0.968;
  m.c = 1.021;
  m.rho = 0.0297;
  m.phi = -0.0401;
  m.lambda = 0.0454;
  m.bias_nT = Eigen::Vector3d(2400.0, -3100.0, 1800.0);
  m.s_nT_per_unit.resize(3, k);
  for (int c = 0; c < k; ++c) {
    for (int a = 0; a < 3; ++a)
      m.s_nT_per_unit(a, c) = 1000.0 + 700.0 * ((3 * c + a) % 3) - 2000.0 * ((c + a) % 2);
  }
  return m;
}

/// Fills a data set of n samples and k channels; the arrays are allocated once, in place.
inline Dataset SyntheticData(Eigen::Index n, int k, std::uint64_t seed = 1) {
  Dataset d;
  d.source = "synthetic";
  d.raw_nT.resize(3, n);
  d.aux.resize(k, n);
  d.ref_nT.resize(n);
  for (int c = 0; c < k; ++c) d.aux_names.push_back("u" + std::to_string(c));
  const SensorModel truth = SyntheticTruth(k);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::VectorXd u(k);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i);
    // Tumble: direction from two incommensurate rotations.
    const double th = 0.0873 * t, ph = 0.0311 * t + 0.5 * std::sin(0.0013 * t);
    const Eigen::Vector3d dir(std::cos(th) * std::cos(ph), std::sin(th) * std::cos(ph),
                              std::sin(ph));
    const double orbit = 2 * 3.14159265358979 * t / 5900.0;
    const double mag = 33500.0 + 11500.0 * std::sin(2 * orbit);
    const bool eclipse = std::cos(orbit) < -0.8;
    for (int c = 0; c < k; ++c) {
      const double lit = std::max(0.0, std::cos(th + 1.7 * c) * std::cos(ph * (c + 1)));
      u[c] = eclipse ? 0.0 : std::max(0.0, 0.5 * lit + 0.002 * g(rng));
    }
    Eigen::Vector3d y = truth.Distort(mag * dir, u);
    for (int a = 0; a < 3; ++a) y[a] = 128.0 * std::round((y[a] + 60.0 * g(rng)) / 128.0);
    d.raw_nT.col(i) = y;
    if (k > 0) d.aux.col(i) = u;
    d.ref_nT[i] = mag;
  }
  return d;
}

}  // namespace magcal::bench
