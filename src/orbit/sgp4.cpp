// SGP4 initialisation and propagation: Vallado, Crawford, Hujsak & Kelso, "Revisiting Spacetrack
// Report #3", AIAA 2006-6753 (routines initl, sgp4init and sgp4 of the paper's theory, with its
// corrections). Deep-space terms are in deep_space.cpp.
#include "magcal/orbit/sgp4.h"

#include <cmath>
#include <numbers>

#include "deep_space.h"
#include "magcal/core/angles.h"
#include "magcal/core/error.h"
#include "magcal/orbit/frames.h"

namespace magcal::orbit {
namespace {

constexpr double kX2o3 = 2.0 / 3.0;

struct GravityConstants {
  double mu_km3_s2, radius_km, xke, j2, j3, j4;
};

GravityConstants Constants(GravityModel model) {
  GravityConstants g{};
  switch (model) {
    case GravityModel::kWgs72Old:
      g.mu_km3_s2 = 398600.79964;
      g.radius_km = 6378.135;
      g.xke = 0.0743669161;
      g.j2 = 0.001082616;
      g.j3 = -0.00000253881;
      g.j4 = -0.00000165597;
      return g;
    case GravityModel::kWgs84:
      g.mu_km3_s2 = 398600.5;
      g.radius_km = 6378.137;
      g.j2 = 0.00108262998905;
      g.j3 = -0.00000253215306;
      g.j4 = -0.00000161098761;
      break;
    case GravityModel::kWgs72:
    default:
      g.mu_km3_s2 = 398600.8;
      g.radius_km = 6378.135;
      g.j2 = 0.001082616;
      g.j3 = -0.00000253881;
      g.j4 = -0.00000165597;
      break;
  }
  // xke: sqrt(mu / a^3) in 1/min, with lengths in Earth radii.
  g.xke = 60.0 / std::sqrt(g.radius_km * g.radius_km * g.radius_km / g.mu_km3_s2);
  return g;
}

/// Greenwich sidereal angle at epoch in AFSPC mode (days since 1970 formula, Vallado et al.
/// 2006, initl).
double GstoAfspc(double epoch_days_1950) {
  const double ts70 = epoch_days_1950 - 7305.0;
  const double ds70 = std::floor(ts70 + 1.0e-8);
  const double tfrac = ts70 - ds70;
  constexpr double c1 = 1.72027916940703639e-2;
  constexpr double thgr70 = 1.7321343856509374;
  constexpr double fk5r = 5.07551419432269442e-15;
  const double c1p2p = c1 + kTwoPi;
  double gsto = std::fmod(thgr70 + c1 * ds70 + c1p2p * tfrac + ts70 * ts70 * fk5r, kTwoPi);
  if (gsto < 0.0) gsto += kTwoPi;
  return gsto;
}

}  // namespace

const char* Sgp4StatusMessage(Sgp4Status status) {
  switch (status) {
    case Sgp4Status::kOk:
      return "ok";
    case Sgp4Status::kMeanEccentricityOutOfRange:
      return "mean eccentricity out of range [-0.001, 1)";
    case Sgp4Status::kMeanMotionNotPositive:
      return "mean motion is not positive";
    case Sgp4Status::kPerturbedEccentricityOutOfRange:
      return "perturbed eccentricity out of range [0, 1]";
    case Sgp4Status::kSemiLatusRectumNegative:
      return "semi-latus rectum is negative";
    case Sgp4Status::kSubOrbitalEpoch:
      return "epoch elements are sub-orbital";
    case Sgp4Status::kDecayed:
      return "satellite has decayed (radius below one Earth radius)";
  }
  return "unknown SGP4 status";
}

bool Sgp4Options::IsValid(std::string* why) const {
  const bool gravity_ok = gravity == GravityModel::kWgs72 || gravity == GravityModel::kWgs72Old ||
                          gravity == GravityModel::kWgs84;
  const bool mode_ok = mode == Sgp4Mode::kImproved || mode == Sgp4Mode::kAfspc;
  if (!gravity_ok && why) *why = "unknown gravity model";
  if (gravity_ok && !mode_ok && why) *why = "unknown operation mode";
  return gravity_ok && mode_ok;
}

// Longer than the usual limit on purpose: a step-by-step transcription of the published initl and
// sgp4init (same variable names and order), so that it can be checked line by line against the
// paper.
Sgp4::Sgp4(const Tle& tle, const Sgp4Options& options) : tle_(tle), options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("SGP4 options: " + why);
  const GravityConstants g = Constants(options.gravity);
  Coefficients& c = c_;
  c.radius_km = g.radius_km;
  c.xke = g.xke;
  c.j2 = g.j2;
  c.j3oj2 = g.j3 / g.j2;
  c.j4 = g.j4;

  // Elements in the theory's units (rad, rad/min).
  constexpr double xpdotp = 1440.0 / kTwoPi;  // rev/day per rad/min
  const double no_kozai = tle.mean_motion_rev_day / xpdotp;
  c.ecco = tle.eccentricity;
  c.inclo = tle.inclination_rad;
  c.nodeo = tle.raan_rad;
  c.argpo = tle.arg_perigee_rad;
  c.mo = tle.mean_anomaly_rad;
  c.bstar = tle.bstar_per_earth_radii;
  // Days since 1950 Jan 0.0 (JD 2433281.5). As in the published code (and so in its
  // verification output), the epoch enters the lunar-solar terms and GMST through the Julian
  // date rounded to one double (a resolution of 40 us); the split date is kept for tsince.
  const double epoch_jd = tle.epoch_jd.day + tle.epoch_jd.fraction;
  const double epoch = epoch_jd - 2433281.5;

  // --- initl: un-Kozai the mean motion, auxiliary quantities.
  const double eccsq = c.ecco * c.ecco;
  const double omeosq = 1.0 - eccsq;
  const double rteosq = std::sqrt(omeosq);
  const double cosio = std::cos(c.inclo);
  const double cosio2 = cosio * cosio;
  const double ak = std::pow(c.xke / no_kozai, kX2o3);
  const double d1 = 0.75 * c.j2 * (3.0 * cosio2 - 1.0) / (rteosq * omeosq);
  double del = d1 / (ak * ak);
  const double adel = ak * (1.0 - del * del - del * (1.0 / 3.0 + 134.0 * del * del / 81.0));
  del = d1 / (adel * adel);
  c.no_unkozai = no_kozai / (1.0 + del);
  const double ao = std::pow(c.xke / c.no_unkozai, kX2o3);
  const double sinio = std::sin(c.inclo);
  const double po = ao * omeosq;
  const double con42 = 1.0 - 5.0 * cosio2;
  c.con41 = -con42 - cosio2 - cosio2;
  const double posq = po * po;
  const double rp = ao * (1.0 - c.ecco);
  c.gsto = options.mode == Sgp4Mode::kAfspc ? GstoAfspc(epoch) : GmstRad(JulianDate{epoch_jd, 0.0});

  // --- sgp4init.
  const double ss = 78.0 / c.radius_km + 1.0;
  const double qzms2t = std::pow((120.0 - 78.0) / c.radius_km, 4);
  constexpr double temp4 = 1.5e-12;
  if (omeosq >= 0.0 || c.no_unkozai >= 0.0) {
    c.isimp = rp < (220.0 / c.radius_km + 1.0);
    double sfour = ss;
    double qzms24 = qzms2t;
    const double perige = (rp - 1.0) * c.radius_km;
    // Perigee below 156 km: adjust the atmosphere's s and (q0 - s)^4.
    if (perige < 156.0) {
      sfour = perige - 78.0;
      if (perige < 98.0) sfour = 20.0;
      qzms24 = std::pow((120.0 - sfour) / c.radius_km, 4);
      sfour = sfour / c.radius_km + 1.0;
    }
    const double pinvsq = 1.0 / posq;
    const double tsi = 1.0 / (ao - sfour);
    c.eta = ao * c.ecco * tsi;
    const double etasq = c.eta * c.eta;
    const double eeta = c.ecco * c.eta;
    const double psisq = std::fabs(1.0 - etasq);
    const double coef = qzms24 * std::pow(tsi, 4);
    const double coef1 = coef / std::pow(psisq, 3.5);
    const double cc2 = coef1 * c.no_unkozai *
                       (ao * (1.0 + 1.5 * etasq + eeta * (4.0 + etasq)) +
                        0.375 * c.j2 * tsi / psisq * c.con41 * (8.0 + 3.0 * etasq * (8.0 + etasq)));
    c.cc1 = c.bstar * cc2;
    double cc3 = 0.0;
    if (c.ecco > 1.0e-4) cc3 = -2.0 * coef * tsi * c.j3oj2 * c.no_unkozai * sinio / c.ecco;
    c.x1mth2 = 1.0 - cosio2;
    c.cc4 =
        2.0 * c.no_unkozai * coef1 * ao * omeosq *
        (c.eta * (2.0 + 0.5 * etasq) + c.ecco * (0.5 + 2.0 * etasq) -
         c.j2 * tsi / (ao * psisq) *
             (-3.0 * c.con41 * (1.0 - 2.0 * eeta + etasq * (1.5 - 0.5 * eeta)) +
              0.75 * c.x1mth2 * (2.0 * etasq - eeta * (1.0 + etasq)) * std::cos(2.0 * c.argpo)));
    c.cc5 = 2.0 * coef1 * ao * omeosq * (1.0 + 2.75 * (etasq + eeta) + eeta * etasq);
    const double cosio4 = cosio2 * cosio2;
    const double temp1 = 1.5 * c.j2 * pinvsq * c.no_unkozai;
    const double temp2 = 0.5 * temp1 * c.j2 * pinvsq;
    const double temp3 = -0.46875 * c.j4 * pinvsq * pinvsq * c.no_unkozai;
    c.mdot = c.no_unkozai + 0.5 * temp1 * rteosq * c.con41 +
             0.0625 * temp2 * rteosq * (13.0 - 78.0 * cosio2 + 137.0 * cosio4);
    c.argpdot = -0.5 * temp1 * con42 + 0.0625 * temp2 * (7.0 - 114.0 * cosio2 + 395.0 * cosio4) +
                temp3 * (3.0 - 36.0 * cosio2 + 49.0 * cosio4);
    const double xhdot1 = -temp1 * cosio;
    c.nodedot =
        xhdot1 + (0.5 * temp2 * (4.0 - 19.0 * cosio2) + 2.0 * temp3 * (3.0 - 7.0 * cosio2)) * cosio;
    const double xpidot = c.argpdot + c.nodedot;
    c.omgcof = c.bstar * cc3 * std::cos(c.argpo);
    c.xmcof = 0.0;
    if (c.ecco > 1.0e-4) c.xmcof = -kX2o3 * coef * c.bstar / eeta;
    c.nodecf = 3.5 * omeosq * xhdot1 * c.cc1;
    c.t2cof = 1.5 * c.cc1;
    // Division by (1 + cos i) guarded for i = 180 deg.
    if (std::fabs(cosio + 1.0) > 1.5e-12)
      c.xlcof = -0.25 * c.j3oj2 * sinio * (3.0 + 5.0 * cosio) / (1.0 + cosio);
    else
      c.xlcof = -0.25 * c.j3oj2 * sinio * (3.0 + 5.0 * cosio) / temp4;
    c.aycof = -0.5 * c.j3oj2 * sinio;
    const double delmotemp = 1.0 + c.eta * std::cos(c.mo);
    c.delmo = delmotemp * delmotemp * delmotemp;
    c.sinmao = std::sin(c.mo);
    c.x7thm1 = 7.0 * cosio2 - 1.0;

    // Deep space: period >= 225 minutes.
    if (kTwoPi / c.no_unkozai >= 225.0) {
      deep_space_ = true;
      c.isimp = true;
      const detail::DeepSpaceCommon d = detail::ComputeDeepSpaceCommon(epoch, c);
      detail::InitDeepSpace(d, eccsq, xpidot, c);
    }

    if (!c.isimp) {
      const double cc1sq = c.cc1 * c.cc1;
      c.d2 = 4.0 * ao * tsi * cc1sq;
      const double temp = c.d2 * tsi * c.cc1 / 3.0;
      c.d3 = (17.0 * ao + sfour) * temp;
      c.d4 = 0.5 * temp * ao * tsi * (221.0 * ao + 31.0 * sfour) * c.cc1;
      c.t3cof = c.d2 + 2.0 * cc1sq;
      c.t4cof = 0.25 * (3.0 * c.d3 + c.cc1 * (12.0 * c.d2 + 10.0 * cc1sq));
      c.t5cof = 0.2 * (3.0 * c.d4 + 12.0 * c.cc1 * c.d3 + 6.0 * c.d2 * c.d2 +
                       15.0 * cc1sq * (2.0 * c.d2 + cc1sq));
    }
  }
  // The published sgp4init ends with a propagation to the epoch; its status is the set's.
  init_status_ = Sgp4Status::kOk;
  init_status_ = Propagate(0.0).status;
}

double Sgp4::MinutesSinceEpoch(const JulianDate& jd) const {
  return ((jd.day - tle_.epoch_jd.day) + (jd.fraction - tle_.epoch_jd.fraction)) * 1440.0;
}

Sgp4Result Sgp4::PropagateJulian(const JulianDate& jd_utc) const {
  return Propagate(MinutesSinceEpoch(jd_utc));
}

Sgp4Result Sgp4::PropagateUnix(double unix_s) const {
  return Propagate((unix_s - tle_.epoch_unix_s) / 60.0);
}

// Longer than the usual limit on purpose: a step-by-step transcription of the published sgp4
// routine (same variable names and order), so that it can be checked line by line against the
// paper.
Sgp4Result Sgp4::Propagate(double t) const {
  const Coefficients& c = c_;
  Sgp4Result out;
  if (init_status_ != Sgp4Status::kOk && init_status_ != Sgp4Status::kDecayed) {
    out.status = init_status_;
    return out;
  }
  constexpr double temp4 = 1.5e-12;
  const double vkmpersec = c.radius_km * c.xke / 60.0;

  // Secular gravity and atmospheric drag.
  const double xmdf = c.mo + c.mdot * t;
  const double argpdf = c.argpo + c.argpdot * t;
  const double nodedf = c.nodeo + c.nodedot * t;
  double argpm = argpdf;
  double mm = xmdf;
  const double t2 = t * t;
  double nodem = nodedf + c.nodecf * t2;
  double tempa = 1.0 - c.cc1 * t;
  double tempe = c.bstar * c.cc4 * t;
  double templ = c.t2cof * t2;
  if (!c.isimp) {
    const double delomg = c.omgcof * t;
    const double delmtemp = 1.0 + c.eta * std::cos(xmdf);
    const double delm = c.xmcof * (delmtemp * delmtemp * delmtemp - c.delmo);
    const double temp = delomg + delm;
    mm = xmdf + temp;
    argpm = argpdf - temp;
    const double t3 = t2 * t;
    const double t4 = t3 * t;
    tempa = tempa - c.d2 * t2 - c.d3 * t3 - c.d4 * t4;
    tempe = tempe + c.bstar * c.cc5 * (std::sin(mm) - c.sinmao);
    templ = templ + c.t3cof * t3 + t4 * (c.t4cof + t * c.t5cof);
  }
  double nm = c.no_unkozai;
  double em = c.ecco;
  double inclm = c.inclo;
  if (deep_space_) detail::ApplyDeepSpaceSecular(c, t, em, argpm, inclm, mm, nodem, nm);

  if (nm <= 0.0) {
    out.status = Sgp4Status::kMeanMotionNotPositive;
    return out;
  }
  const double am = std::pow(c.xke / nm, kX2o3) * tempa * tempa;
  nm = c.xke / std::pow(am, 1.5);
  em -= tempe;
  if (em >= 1.0 || em < -0.001) {
    out.status = Sgp4Status::kMeanEccentricityOutOfRange;
    return out;
  }
  if (em < 1.0e-6) em = 1.0e-6;
  mm += c.no_unkozai * templ;
  double xlm = mm + argpm + nodem;
  nodem = std::fmod(nodem, kTwoPi);
  argpm = std::fmod(argpm, kTwoPi);
  xlm = std::fmod(xlm, kTwoPi);
  mm = std::fmod(xlm - argpm - nodem, kTwoPi);

  // Lunar-solar periodics.
  double ep = em, xincp = inclm, argpp = argpm, nodep = nodem, mp = mm;
  double sinip = std::sin(inclm), cosip = std::cos(inclm);
  double aycof = c.aycof, xlcof = c.xlcof;
  double con41 = c.con41, x1mth2 = c.x1mth2, x7thm1 = c.x7thm1;
  if (deep_space_) {
    detail::ApplyDeepSpacePeriodics(c, t, options_.mode, ep, xincp, nodep, argpp, mp);
    if (xincp < 0.0) {
      xincp = -xincp;
      nodep += kPi;
      argpp -= kPi;
    }
    if (ep < 0.0 || ep > 1.0) {
      out.status = Sgp4Status::kPerturbedEccentricityOutOfRange;
      return out;
    }
    sinip = std::sin(xincp);
    cosip = std::cos(xincp);
    aycof = -0.5 * c.j3oj2 * sinip;
    if (std::fabs(cosip + 1.0) > 1.5e-12)
      xlcof = -0.25 * c.j3oj2 * sinip * (3.0 + 5.0 * cosip) / (1.0 + cosip);
    else
      xlcof = -0.25 * c.j3oj2 * sinip * (3.0 + 5.0 * cosip) / temp4;
  }

  // Long-period periodics.
  const double axnl = ep * std::cos(argpp);
  double temp = 1.0 / (am * (1.0 - ep * ep));
  const double aynl = ep * std::sin(argpp) + temp * aycof;
  const double xl = mp + argpp + nodep + temp * xlcof * axnl;

  // Kepler's equation (Newton-Raphson, steps limited to 0.95 rad, at most 10 iterations).
  const double u = std::fmod(xl - nodep, kTwoPi);
  double eo1 = u;
  double tem5 = 9999.9;
  double sineo1 = 0.0, coseo1 = 0.0;
  for (int ktr = 1; std::fabs(tem5) >= 1.0e-12 && ktr <= 10; ++ktr) {
    sineo1 = std::sin(eo1);
    coseo1 = std::cos(eo1);
    tem5 = 1.0 - coseo1 * axnl - sineo1 * aynl;
    tem5 = (u - aynl * coseo1 + axnl * sineo1 - eo1) / tem5;
    if (std::fabs(tem5) >= 0.95) tem5 = tem5 > 0.0 ? 0.95 : -0.95;
    eo1 += tem5;
  }

  // Short-period periodics.
  const double ecose = axnl * coseo1 + aynl * sineo1;
  const double esine = axnl * sineo1 - aynl * coseo1;
  const double el2 = axnl * axnl + aynl * aynl;
  const double pl = am * (1.0 - el2);
  if (pl < 0.0) {
    out.status = Sgp4Status::kSemiLatusRectumNegative;
    return out;
  }
  const double rl = am * (1.0 - ecose);
  const double rdotl = std::sqrt(am) * esine / rl;
  const double rvdotl = std::sqrt(pl) / rl;
  const double betal = std::sqrt(1.0 - el2);
  temp = esine / (1.0 + betal);
  const double sinu = am / rl * (sineo1 - aynl - axnl * temp);
  const double cosu = am / rl * (coseo1 - axnl + aynl * temp);
  double su = std::atan2(sinu, cosu);
  const double sin2u = (cosu + cosu) * sinu;
  const double cos2u = 1.0 - 2.0 * sinu * sinu;
  temp = 1.0 / pl;
  const double temp1 = 0.5 * c.j2 * temp;
  const double temp2 = temp1 * temp;
  if (deep_space_) {
    const double cosisq = cosip * cosip;
    con41 = 3.0 * cosisq - 1.0;
    x1mth2 = 1.0 - cosisq;
    x7thm1 = 7.0 * cosisq - 1.0;
  }
  const double mrt = rl * (1.0 - 1.5 * temp2 * betal * con41) + 0.5 * temp1 * x1mth2 * cos2u;
  su -= 0.25 * temp2 * x7thm1 * sin2u;
  const double xnode = nodep + 1.5 * temp2 * cosip * sin2u;
  const double xinc = xincp + 1.5 * temp2 * cosip * sinip * cos2u;
  const double mvt = rdotl - nm * temp1 * x1mth2 * sin2u / c.xke;
  const double rvdot = rvdotl + nm * temp1 * (x1mth2 * cos2u + 1.5 * con41) / c.xke;

  // Orientation vectors.
  const double sinsu = std::sin(su), cossu = std::cos(su);
  const double snod = std::sin(xnode), cnod = std::cos(xnode);
  const double sini = std::sin(xinc), cosi = std::cos(xinc);
  const double xmx = -snod * cosi;
  const double xmy = cnod * cosi;
  const Eigen::Vector3d uvec(xmx * sinsu + cnod * cossu, xmy * sinsu + snod * cossu, sini * sinsu);
  const Eigen::Vector3d vvec(xmx * cossu - cnod * sinsu, xmy * cossu - snod * sinsu, sini * cossu);
  out.r_teme_km = (mrt * c.radius_km) * uvec;
  out.v_teme_km_s = (mvt * vkmpersec) * uvec + (rvdot * vkmpersec) * vvec;
  out.status = mrt < 1.0 ? Sgp4Status::kDecayed : Sgp4Status::kOk;
  return out;
}

}  // namespace magcal::orbit
