#pragma once
// Schmidt semi-normalised spherical-harmonic synthesis of an internal potential field.
//
//   V(r, theta, lambda) = a sum_{n=1}^{N} (a/r)^(n+1) sum_{m=0}^{n}
//                         (g_n^m cos(m lambda) + h_n^m sin(m lambda)) P_n^m(cos theta)
//
// and B = -grad V, returned in the local geocentric north-east-down frame (WMM2025 Technical
// Report, NOAA NCEI / BGS, eq. 4 and 10-12):
//   X' = sum (a/r)^(n+2) sum (g cos + h sin) dP_n^m/dtheta        (north, = -B_theta)
//   Y' = sum (a/r)^(n+2) sum m (g sin - h cos) P_n^m / sin(theta)   (east,  = B_lambda)
//   Z' = -sum (n+1) (a/r)^(n+2) sum (g cos + h sin) P_n^m          (down,  = -B_r)
//
// The Legendre functions are computed without any division by sin(theta), so the poles need no
// special case: for m >= 1 the recursion is run on R_n^m = P_n^m / sin(theta), which obeys the
// same three-term recursion in n as P_n^m (it is linear) from the seed R_m^m = k_m sin^(m-1),
// and P_n^m = sin(theta) R_n^m. The theta-derivatives follow from the identity
//   sin(theta) dP_n^m/dtheta = n cos(theta) P_n^m - sqrt(n^2 - m^2) P_{n-1}^m
// (i.e. dP_n^m/dtheta = n cos R_n^m - sqrt(n^2 - m^2) R_{n-1}^m for m >= 1) and, for m = 0,
//   dP_n^0/dtheta = -sqrt(n (n+1) / 2) P_n^1.
// The recursions themselves (Schmidt semi-normalised, no Condon-Shortley phase) are those of the
// WMM2025 Technical Report, section 1.2 (Schmidt semi-normalisation as there):
//   P_n^n = sqrt((2n-1)/(2n)) sin P_{n-1}^{n-1}   (n >= 2),  P_1^1 = sin,  P_0^0 = 1
//   P_n^m = ((2n-1) cos P_{n-1}^m - sqrt((n-1)^2 - m^2) P_{n-2}^m) / sqrt(n^2 - m^2).

#include <Eigen/Core>

#include "magcal/field/gauss_coefficients.h"

namespace magcal::field {

/// A point for the synthesis, with its trigonometric values precomputed (geocentric).
struct SynthesisPoint {
  double radius_km = 0.0;  ///< distance from the centre (km), > 0
  double sin_lat = 0.0;    ///< sin(geocentric latitude) = cos(colatitude)
  double cos_lat = 1.0;    ///< cos(geocentric latitude) = sin(colatitude), >= 0
  double sin_lon = 0.0;    ///< sin(longitude)
  double cos_lon = 1.0;    ///< cos(longitude)
};

/// A read-only view of packed coefficients (see PackedIndex) of degrees 1..degree.
struct CoefficientView {
  int degree = 0;
  const double* g = nullptr;  ///< NumPacked(degree) values
  const double* h = nullptr;  ///< NumPacked(degree) values
};
inline CoefficientView View(const GaussCoefficients& c) {
  return {c.degree, c.g.data(), c.h.data()};
}

/// B (geocentric NED, nT) of coefficients `c` (nT) with reference radius a (km) at `p`; if
/// `rate` is given (nT/yr) and `bdot_ned` is not null, also the rate of B (nT/yr) from the same
/// Legendre values. Allocation-free. Degrees above kMaxDegree are not allowed (checked by the
/// callers that build coefficients).
void SynthesizeNed(const CoefficientView& c, const CoefficientView* rate,
                   double reference_radius_km, const SynthesisPoint& p, Eigen::Vector3d* b_ned_nT,
                   Eigen::Vector3d* bdot_ned_nT_per_yr);

/// The potential V (nT km) of coefficients `c` at `p` (for tests: B = -grad V).
double SynthesizePotential(const CoefficientView& c, double reference_radius_km,
                           const SynthesisPoint& p);

}  // namespace magcal::field
