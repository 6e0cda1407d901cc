#pragma once
// Deep-space (SDP4) parts of SGP4, internal to magcal_orbit: the lunar-solar common terms
// (dscom), their periodics (dpper), the secular and resonance initialisation (dsinit) and the
// resonance integrator (dspace) of Vallado, Crawford, Hujsak & Kelso, AIAA 2006-6753.
// Angles in rad, time in minutes since epoch, mean motion in rad/min.

#include "magcal/orbit/sgp4.h"

namespace magcal::orbit::detail {

/// Output of the lunar-solar common terms at epoch (dscom), besides what goes into the
/// coefficients (e3, ee2, peo.., se2.., sgh2.., xgh2.., zmol, zmos are written there directly).
struct DeepSpaceCommon {
  double sinim, cosim, emsq, em, nm;
  double s1, s2, s3, s4, s5, ss1, ss2, ss3, ss4, ss5;
  double sz1, sz3, sz11, sz13, sz21, sz23, sz31, sz33;
  double z1, z3, z11, z13, z21, z23, z31, z33;
};

/// Lunar-solar terms at epoch. `epoch_days_1950` is days since 1950 Jan 0.0 UTC. Fills the
/// periodic coefficients of `c` and returns the rest for InitDeepSpace.
DeepSpaceCommon ComputeDeepSpaceCommon(double epoch_days_1950, Sgp4::Coefficients& c);

/// Secular rates and resonance coefficients (dsinit, at t = 0). `mdot`, `nodedot`, `xpidot` are
/// the near-earth secular rates (rad/min); `eccsq` the squared eccentricity at epoch.
void InitDeepSpace(const DeepSpaceCommon& d, double eccsq, double xpidot, Sgp4::Coefficients& c);

/// Lunar-solar periodics (dpper) applied to the mean elements at `t_min`.
void ApplyDeepSpacePeriodics(const Sgp4::Coefficients& c, double t_min, Sgp4Mode mode, double& ep,
                             double& inclp, double& nodep, double& argpp, double& mp);

/// Deep-space secular terms and resonance integration (dspace) to `t_min`: updates the mean
/// elements and returns the mean motion nm (rad/min).
void ApplyDeepSpaceSecular(const Sgp4::Coefficients& c, double t_min, double& em, double& argpm,
                           double& inclm, double& mm, double& nodem, double& nm);

}  // namespace magcal::orbit::detail
