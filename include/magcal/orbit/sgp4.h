#pragma once
// SGP4/SDP4 orbit propagation from a TLE: near-earth (SGP4, with the simplified drag model for
// perigees below 220 km) and deep-space (SDP4: lunar-solar secular and periodic terms, 12-hour
// and 24-hour geopotential resonances), as published by D. A. Vallado, P. Crawford, R. Hujsak
// and T. S. Kelso, "Revisiting Spacetrack Report #3", AIAA 2006-6753 (2006), with its
// corrections ("sgp4fix"). Output: position and velocity in the TEME frame (true equator, mean
// equinox of date) of the TLE's theory.
//
// Units: km, km/s, minutes since the TLE epoch, radians. Time is UTC (UT1 = UTC assumed).
//
// Outcomes of the theory (eccentricity out of range, decay, ...) are a typed status, never an
// exception: a caller propagating a whole pass decides what to do with the points that fail.

#include <Eigen/Core>
#include <limits>
#include <string>

#include "magcal/core/time.h"
#include "magcal/orbit/tle.h"

namespace magcal::orbit {

/// Outcome of SGP4 initialisation or propagation. The numeric values are those of Vallado et
/// al. (2006) (the verification set's error codes).
enum class Sgp4Status {
  kOk = 0,
  kMeanEccentricityOutOfRange = 1,       ///< mean eccentricity not in [-0.001, 1)
  kMeanMotionNotPositive = 2,            ///< mean motion <= 0
  kPerturbedEccentricityOutOfRange = 3,  ///< eccentricity after lunar-solar terms not in [0, 1]
  kSemiLatusRectumNegative = 4,          ///< semi-latus rectum < 0
  kSubOrbitalEpoch = 5,                  ///< (unused since 2006: kept for the numbering)
  kDecayed = 6,                          ///< radius below one Earth radius: the satellite decayed
};

/// A short English description of a status (e.g. "satellite has decayed").
const char* Sgp4StatusMessage(Sgp4Status status);

/// Gravity constants of the theory. SGP4's TLEs are fitted with WGS-72, so kWgs72 is the only
/// correct choice for real TLEs; the others exist for comparison with other software.
enum class GravityModel {
  kWgs72,     ///< WGS-72 (mu 398600.8 km^3/s^2, a 6378.135 km): the standard
  kWgs72Old,  ///< WGS-72 with Spacetrack Report #3's rounded xke = 0.0743669161
  kWgs84,     ///< WGS-84 (mu 398600.5, a 6378.137 km; J2..J4 of EGM-96)
};

/// The two operation modes of Vallado et al. (2006).
enum class Sgp4Mode {
  kImproved,  ///< 'i': GMST at epoch from the IAU-82 formula; no forced node wrap (the default)
  kAfspc,     ///< 'a': AFSPC compatibility (epoch GMST from the 1970 formula; node wrapped to [0, 2
              ///< pi))
};

/// Options of the propagator.
struct Sgp4Options {
  GravityModel gravity = GravityModel::kWgs72;  ///< default WGS-72 (what TLEs are fitted with)
  Sgp4Mode mode = Sgp4Mode::kImproved;          ///< default improved mode ('i')

  /// True if the options are usable (always, for now); otherwise false with the reason in `why`.
  bool IsValid(std::string* why = nullptr) const;
};

/// Position and velocity from one propagation.
struct Sgp4Result {
  Sgp4Status status = Sgp4Status::kOk;
  /// Position (km) and velocity (km/s) in TEME. NaN unless status is kOk or kDecayed (the theory
  /// still gives a position for a decayed orbit, below the Earth's surface).
  Eigen::Vector3d r_teme_km = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d v_teme_km_s = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  bool ok() const { return status == Sgp4Status::kOk; }
};

/// SGP4/SDP4 propagator for one element set. Immutable after construction, so one object may be
/// used from many threads. Deep-space resonance integration restarts from the epoch on every
/// call (the results are identical to a stateful integrator's; the cost grows with |t| at one
/// 720-minute step per half day for resonant orbits only).
class Sgp4 {
 public:
  /// Initialises the theory (Vallado et al. 2006, sgp4init). Numerical failures of the element
  /// set (e.g. eccentricity out of range) are reported by init_status(), not thrown. Throws
  /// InputError only if `options` are not valid.
  explicit Sgp4(const Tle& tle, const Sgp4Options& options = {});

  /// Propagates to `minutes_since_epoch` (may be negative).
  Sgp4Result Propagate(double minutes_since_epoch) const;
  /// Propagates to a UTC Unix time (s).
  Sgp4Result PropagateUnix(double unix_s) const;
  /// Propagates to a UTC split Julian date (the most precise form of an absolute time).
  Sgp4Result PropagateJulian(const JulianDate& jd_utc) const;

  /// Minutes since the epoch of a split Julian date.
  double MinutesSinceEpoch(const JulianDate& jd_utc) const;

  /// Status of initialisation (the propagation at the epoch): kOk if the set is usable.
  Sgp4Status init_status() const { return init_status_; }
  /// True if the deep-space (SDP4) branch is used: period >= 225 minutes.
  bool deep_space() const { return deep_space_; }
  /// The element set.
  const Tle& tle() const { return tle_; }
  const Sgp4Options& options() const { return options_; }
  /// Un-Kozai'd (Brouwer) mean motion at epoch (rad/min).
  double mean_motion_rad_min() const { return c_.no_unkozai; }

  /// Everything sgp4init computes (WGS constants, secular rates, drag and deep-space
  /// coefficients). Public so tests and benchmarks can see it; not meant for users.
  struct Coefficients {
    // Gravity constants.
    double radius_km, xke, j2, j3oj2, j4;
    // Mean elements at epoch.
    double ecco, inclo, nodeo, argpo, mo, no_unkozai, bstar;
    // Near-earth.
    bool isimp;
    double aycof, con41, cc1, cc4, cc5, d2, d3, d4, delmo, eta, argpdot, omgcof, sinmao, t2cof,
        t3cof, t4cof, t5cof, x1mth2, x7thm1, mdot, nodedot, xlcof, xmcof, nodecf;
    // Deep space.
    int irez;
    double gsto;
    double d2201, d2211, d3210, d3222, d4410, d4422, d5220, d5232, d5421, d5433, dedt, del1, del2,
        del3, didt, dmdt, dnodt, domdt, e3, ee2, peo, pgho, pho, pinco, plo, se2, se3, sgh2, sgh3,
        sgh4, sh2, sh3, si2, si3, sl2, sl3, sl4, xfact, xgh2, xgh3, xgh4, xh2, xh3, xi2, xi3, xl2,
        xl3, xl4, xlamo, zmol, zmos;
  };

 private:
  Tle tle_;
  Sgp4Options options_;
  Coefficients c_{};
  bool deep_space_ = false;
  Sgp4Status init_status_ = Sgp4Status::kOk;
};

}  // namespace magcal::orbit
