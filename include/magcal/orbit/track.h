#pragma once
// An orbit sampled in time: SGP4 propagation, TEME -> ECEF, ECEF -> geodetic (WGS84).
// The convenience layer the CLI, the reference-field code and the simulator use.

#include <Eigen/Core>
#include <vector>

#include "magcal/geo/wgs84.h"
#include "magcal/orbit/frames.h"
#include "magcal/orbit/sgp4.h"

namespace magcal::orbit {

/// One sample of an orbit. Times UTC; UT1 = UTC for the Earth's rotation.
struct TrackPoint {
  double unix_s = 0.0;                     ///< UTC Unix time (s)
  double minutes_since_epoch = 0.0;        ///< time since the TLE epoch (min)
  Eigen::Vector3d r_teme_km, v_teme_km_s;  ///< SGP4 output, TEME (km, km/s)
  Eigen::Vector3d r_ecef_km, v_ecef_km_s;  ///< Earth-fixed (km, km/s), polar motion zero
  geo::Geodetic geodetic;                  ///< WGS84 latitude/longitude (rad) and height (km)
};

/// ECEF positions (km, 3 x N) of a satellite at the given UTC Unix times (s). Throws InputError
/// naming the first time (ISO 8601 and Unix s) at which propagation fails (decayed, eccentricity
/// out of range, ...), with SGP4's reason.
Eigen::Matrix3Xd PositionsEcefKm(const Sgp4& sgp4, const Eigen::VectorXd& unix_s);

/// Samples the orbit at start, start + step, ... up to and including end (UTC Unix s; end is
/// included if it falls on a step within 1 us). Throws InputError if step_s <= 0, end < start,
/// more than `max_points` points (136 bytes of memory each) are asked for, or propagation fails
/// at some time (as PositionsEcefKm).
std::vector<TrackPoint> SampleTrack(const Sgp4& sgp4, double start_unix_s, double end_unix_s,
                                    double step_s, std::size_t max_points = 5000000);

/// One point (throws InputError as PositionsEcefKm if propagation fails).
TrackPoint TrackPointAt(const Sgp4& sgp4, double unix_s);

}  // namespace magcal::orbit
