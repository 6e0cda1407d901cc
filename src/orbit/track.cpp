// Orbit sampling: SGP4 -> TEME -> ECEF -> WGS84 geodetic.
#include "magcal/orbit/track.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "magcal/core/error.h"
#include "magcal/core/time.h"

namespace magcal::orbit {
namespace {

[[noreturn]] void FailAt(const Sgp4& sgp4, double unix_s, Sgp4Status status) {
  std::ostringstream msg;
  msg.precision(3);
  msg << std::fixed << "SGP4 propagation of satellite " << sgp4.tle().satellite_number;
  if (!sgp4.tle().name.empty()) msg << " (" << sgp4.tle().name << ")";
  msg << " failed at " << FormatIso8601Utc(unix_s, 3) << " (Unix " << unix_s << " s, "
      << (unix_s - sgp4.tle().epoch_unix_s) / kSecondsPerDay << " days from the TLE epoch "
      << FormatIso8601Utc(sgp4.tle().epoch_unix_s, 3) << "): " << Sgp4StatusMessage(status)
      << " (SGP4 error " << static_cast<int>(status) << ")";
  throw InputError(msg.str());
}

}  // namespace

TrackPoint TrackPointAt(const Sgp4& sgp4, double unix_s) {
  TrackPoint p;
  p.unix_s = unix_s;
  const JulianDate jd = JulianDateFromUnix(unix_s);
  p.minutes_since_epoch = sgp4.MinutesSinceEpoch(jd);
  const Sgp4Result s = sgp4.Propagate(p.minutes_since_epoch);
  if (!s.ok()) FailAt(sgp4, unix_s, s.status);
  p.r_teme_km = s.r_teme_km;
  p.v_teme_km_s = s.v_teme_km_s;
  TemeToEcef(jd, s.r_teme_km, s.v_teme_km_s, &p.r_ecef_km, &p.v_ecef_km_s);
  p.geodetic = geo::EcefToGeodetic(p.r_ecef_km);
  return p;
}

Eigen::Matrix3Xd PositionsEcefKm(const Sgp4& sgp4, const Eigen::VectorXd& unix_s) {
  Eigen::Matrix3Xd r(3, unix_s.size());
  for (Eigen::Index i = 0; i < unix_s.size(); ++i) {
    const JulianDate jd = JulianDateFromUnix(unix_s[i]);
    const Sgp4Result s = sgp4.Propagate(sgp4.MinutesSinceEpoch(jd));
    if (!s.ok()) FailAt(sgp4, unix_s[i], s.status);
    r.col(i) = EcefFromTeme(jd) * s.r_teme_km;
  }
  return r;
}

std::vector<TrackPoint> SampleTrack(const Sgp4& sgp4, double start_unix_s, double end_unix_s,
                                    double step_s, std::size_t max_points) {
  if (!(step_s > 0.0) || !std::isfinite(step_s))
    throw InputError("the time step must be a positive number of seconds", "--step");
  if (!std::isfinite(start_unix_s) || !std::isfinite(end_unix_s) || end_unix_s < start_unix_s)
    throw InputError("the end time must not be before the start time", "--end");
  const double count = std::floor((end_unix_s - start_unix_s) / step_s + 1e-6 / step_s) + 1.0;
  if (!(count <= static_cast<double>(max_points))) {
    char n[32];
    std::snprintf(n, sizeof n, "%.4g", count);
    throw InputError(std::string("the time span and step give ") + n +
                         " points, more than the limit of " + std::to_string(max_points) +
                         " (use a larger --step or a shorter span)",
                     "--step");
  }
  const std::size_t n = static_cast<std::size_t>(count);
  std::vector<TrackPoint> track;
  track.reserve(n);
  // Times as start + i * step (no accumulated rounding).
  for (std::size_t i = 0; i < n; ++i)
    track.push_back(TrackPointAt(sgp4, start_unix_s + static_cast<double>(i) * step_s));
  return track;
}

}  // namespace magcal::orbit
