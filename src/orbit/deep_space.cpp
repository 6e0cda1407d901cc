// Deep-space (SDP4) terms of SGP4: Vallado, Crawford, Hujsak & Kelso, "Revisiting Spacetrack
// Report #3", AIAA 2006-6753, sections on dscom, dpper, dsinit and dspace (Hoots & Roehrich's
// Spacetrack Report #3 deep-space model with the 2006 corrections). The constants are those of
// the published theory.
#include "deep_space.h"

#include <cmath>
#include <numbers>

#include "magcal/core/angles.h"

namespace magcal::orbit::detail {
namespace {

constexpr double kX2o3 = 2.0 / 3.0;

// Solar and lunar constants (Spacetrack Report #3).
constexpr double kZes = 0.01675;        // solar eccentricity
constexpr double kZel = 0.05490;        // lunar eccentricity
constexpr double kZns = 1.19459e-5;     // solar mean motion (rad/min)
constexpr double kZnl = 1.5835218e-4;   // lunar mean motion (rad/min)
constexpr double kC1ss = 2.9864797e-6;  // solar perturbation coefficient
constexpr double kC1l = 4.7968065e-7;   // lunar perturbation coefficient
constexpr double kZsinis = 0.39785416;  // sin / cos of the obliquity of the ecliptic
constexpr double kZcosis = 0.91744867;
constexpr double kZcosgs = 0.1945905;  // cos / sin of the solar argument of perigee
constexpr double kZsings = -0.98088458;
constexpr double kRptim = 4.37526908801129966e-3;  // Earth rotation rate (rad/min)

}  // namespace

// Longer than the usual limit on purpose: a step-by-step transcription of the published dscom
// (same variable names and order), so that it can be checked line by line against the paper.
DeepSpaceCommon ComputeDeepSpaceCommon(double epoch_days_1950, Sgp4::Coefficients& c) {
  DeepSpaceCommon d{};
  const double ep = c.ecco, argpp = c.argpo, inclp = c.inclo, nodep = c.nodeo;
  d.nm = c.no_unkozai;
  d.em = ep;
  const double snodm = std::sin(nodep), cnodm = std::cos(nodep);
  const double sinomm = std::sin(argpp), cosomm = std::cos(argpp);
  d.sinim = std::sin(inclp);
  d.cosim = std::cos(inclp);
  d.emsq = d.em * d.em;
  const double betasq = 1.0 - d.emsq;
  const double rtemsq = std::sqrt(betasq);

  c.peo = c.pinco = c.plo = c.pgho = c.pho = 0.0;
  const double day = epoch_days_1950 + 18261.5;  // tc = 0
  const double xnodce = std::fmod(4.5236020 - 9.2422029e-4 * day, kTwoPi);
  const double stem = std::sin(xnodce), ctem = std::cos(xnodce);
  const double zcosil = 0.91375164 - 0.03568096 * ctem;
  const double zsinil = std::sqrt(1.0 - zcosil * zcosil);
  const double zsinhl = 0.089683511 * stem / zsinil;
  const double zcoshl = std::sqrt(1.0 - zsinhl * zsinhl);
  const double gam = 5.8351514 + 0.0019443680 * day;
  double zx = 0.39785416 * stem / zsinil;
  const double zy = zcoshl * ctem + 0.91744867 * zsinhl * stem;
  zx = std::atan2(zx, zy);
  zx = gam + zx - xnodce;
  const double zcosgl = std::cos(zx), zsingl = std::sin(zx);

  // Solar terms first (lsflg 1), then lunar (lsflg 2).
  double zcosg = kZcosgs, zsing = kZsings, zcosi = kZcosis, zsini = kZsinis;
  double zcosh = cnodm, zsinh = snodm, cc = kC1ss;
  const double xnoi = 1.0 / d.nm;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0, s5 = 0, s6 = 0, s7 = 0;
  double z1 = 0, z2 = 0, z3 = 0, z11 = 0, z12 = 0, z13 = 0, z21 = 0, z22 = 0, z23 = 0, z31 = 0,
         z32 = 0, z33 = 0;
  double ss1 = 0, ss2 = 0, ss3 = 0, ss4 = 0, ss5 = 0, ss6 = 0, ss7 = 0;
  double sz1 = 0, sz2 = 0, sz3 = 0, sz11 = 0, sz12 = 0, sz13 = 0, sz21 = 0, sz22 = 0, sz23 = 0,
         sz31 = 0, sz32 = 0, sz33 = 0;
  for (int lsflg = 1; lsflg <= 2; ++lsflg) {
    const double a1 = zcosg * zcosh + zsing * zcosi * zsinh;
    const double a3 = -zsing * zcosh + zcosg * zcosi * zsinh;
    const double a7 = -zcosg * zsinh + zsing * zcosi * zcosh;
    const double a8 = zsing * zsini;
    const double a9 = zsing * zsinh + zcosg * zcosi * zcosh;
    const double a10 = zcosg * zsini;
    const double a2 = d.cosim * a7 + d.sinim * a8;
    const double a4 = d.cosim * a9 + d.sinim * a10;
    const double a5 = -d.sinim * a7 + d.cosim * a8;
    const double a6 = -d.sinim * a9 + d.cosim * a10;

    const double x1 = a1 * cosomm + a2 * sinomm;
    const double x2 = a3 * cosomm + a4 * sinomm;
    const double x3 = -a1 * sinomm + a2 * cosomm;
    const double x4 = -a3 * sinomm + a4 * cosomm;
    const double x5 = a5 * sinomm;
    const double x6 = a6 * sinomm;
    const double x7 = a5 * cosomm;
    const double x8 = a6 * cosomm;

    z31 = 12.0 * x1 * x1 - 3.0 * x3 * x3;
    z32 = 24.0 * x1 * x2 - 6.0 * x3 * x4;
    z33 = 12.0 * x2 * x2 - 3.0 * x4 * x4;
    z1 = 3.0 * (a1 * a1 + a2 * a2) + z31 * d.emsq;
    z2 = 6.0 * (a1 * a3 + a2 * a4) + z32 * d.emsq;
    z3 = 3.0 * (a3 * a3 + a4 * a4) + z33 * d.emsq;
    z11 = -6.0 * a1 * a5 + d.emsq * (-24.0 * x1 * x7 - 6.0 * x3 * x5);
    z12 = -6.0 * (a1 * a6 + a3 * a5) +
          d.emsq * (-24.0 * (x2 * x7 + x1 * x8) - 6.0 * (x3 * x6 + x4 * x5));
    z13 = -6.0 * a3 * a6 + d.emsq * (-24.0 * x2 * x8 - 6.0 * x4 * x6);
    z21 = 6.0 * a2 * a5 + d.emsq * (24.0 * x1 * x5 - 6.0 * x3 * x7);
    z22 = 6.0 * (a4 * a5 + a2 * a6) +
          d.emsq * (24.0 * (x2 * x5 + x1 * x6) - 6.0 * (x4 * x7 + x3 * x8));
    z23 = 6.0 * a4 * a6 + d.emsq * (24.0 * x2 * x6 - 6.0 * x4 * x8);
    z1 = z1 + z1 + betasq * z31;
    z2 = z2 + z2 + betasq * z32;
    z3 = z3 + z3 + betasq * z33;
    s3 = cc * xnoi;
    s2 = -0.5 * s3 / rtemsq;
    s4 = s3 * rtemsq;
    s1 = -15.0 * d.em * s4;
    s5 = x1 * x3 + x2 * x4;
    s6 = x2 * x3 + x1 * x4;
    s7 = x2 * x4 - x1 * x3;

    if (lsflg == 1) {
      ss1 = s1;
      ss2 = s2;
      ss3 = s3;
      ss4 = s4;
      ss5 = s5;
      ss6 = s6;
      ss7 = s7;
      sz1 = z1;
      sz2 = z2;
      sz3 = z3;
      sz11 = z11;
      sz12 = z12;
      sz13 = z13;
      sz21 = z21;
      sz22 = z22;
      sz23 = z23;
      sz31 = z31;
      sz32 = z32;
      sz33 = z33;
      zcosg = zcosgl;
      zsing = zsingl;
      zcosi = zcosil;
      zsini = zsinil;
      zcosh = zcoshl * cnodm + zsinhl * snodm;
      zsinh = snodm * zcoshl - cnodm * zsinhl;
      cc = kC1l;
    }
  }
  c.zmol = std::fmod(4.7199672 + 0.22997150 * day - gam, kTwoPi);
  c.zmos = std::fmod(6.2565837 + 0.017201977 * day, kTwoPi);

  // Solar periodic coefficients.
  c.se2 = 2.0 * ss1 * ss6;
  c.se3 = 2.0 * ss1 * ss7;
  c.si2 = 2.0 * ss2 * sz12;
  c.si3 = 2.0 * ss2 * (sz13 - sz11);
  c.sl2 = -2.0 * ss3 * sz2;
  c.sl3 = -2.0 * ss3 * (sz3 - sz1);
  c.sl4 = -2.0 * ss3 * (-21.0 - 9.0 * d.emsq) * kZes;
  c.sgh2 = 2.0 * ss4 * sz32;
  c.sgh3 = 2.0 * ss4 * (sz33 - sz31);
  c.sgh4 = -18.0 * ss4 * kZes;
  c.sh2 = -2.0 * ss2 * sz22;
  c.sh3 = -2.0 * ss2 * (sz23 - sz21);
  // Lunar periodic coefficients.
  c.ee2 = 2.0 * s1 * s6;
  c.e3 = 2.0 * s1 * s7;
  c.xi2 = 2.0 * s2 * z12;
  c.xi3 = 2.0 * s2 * (z13 - z11);
  c.xl2 = -2.0 * s3 * z2;
  c.xl3 = -2.0 * s3 * (z3 - z1);
  c.xl4 = -2.0 * s3 * (-21.0 - 9.0 * d.emsq) * kZel;
  c.xgh2 = 2.0 * s4 * z32;
  c.xgh3 = 2.0 * s4 * (z33 - z31);
  c.xgh4 = -18.0 * s4 * kZel;
  c.xh2 = -2.0 * s2 * z22;
  c.xh3 = -2.0 * s2 * (z23 - z21);

  d.s1 = s1;
  d.s2 = s2;
  d.s3 = s3;
  d.s4 = s4;
  d.s5 = s5;
  d.ss1 = ss1;
  d.ss2 = ss2;
  d.ss3 = ss3;
  d.ss4 = ss4;
  d.ss5 = ss5;
  d.sz1 = sz1;
  d.sz3 = sz3;
  d.sz11 = sz11;
  d.sz13 = sz13;
  d.sz21 = sz21;
  d.sz23 = sz23;
  d.sz31 = sz31;
  d.sz33 = sz33;
  d.z1 = z1;
  d.z3 = z3;
  d.z11 = z11;
  d.z13 = z13;
  d.z21 = z21;
  d.z23 = z23;
  d.z31 = z31;
  d.z33 = z33;
  return d;
}

void ApplyDeepSpacePeriodics(const Sgp4::Coefficients& c, double t, Sgp4Mode mode, double& ep,
                             double& inclp, double& nodep, double& argpp, double& mp) {
  // Solar.
  double zm = c.zmos + kZns * t;
  double zf = zm + 2.0 * kZes * std::sin(zm);
  double sinzf = std::sin(zf);
  double f2 = 0.5 * sinzf * sinzf - 0.25;
  double f3 = -0.5 * sinzf * std::cos(zf);
  const double ses = c.se2 * f2 + c.se3 * f3;
  const double sis = c.si2 * f2 + c.si3 * f3;
  const double sls = c.sl2 * f2 + c.sl3 * f3 + c.sl4 * sinzf;
  const double sghs = c.sgh2 * f2 + c.sgh3 * f3 + c.sgh4 * sinzf;
  const double shs = c.sh2 * f2 + c.sh3 * f3;
  // Lunar.
  zm = c.zmol + kZnl * t;
  zf = zm + 2.0 * kZel * std::sin(zm);
  sinzf = std::sin(zf);
  f2 = 0.5 * sinzf * sinzf - 0.25;
  f3 = -0.5 * sinzf * std::cos(zf);
  const double sel = c.ee2 * f2 + c.e3 * f3;
  const double sil = c.xi2 * f2 + c.xi3 * f3;
  const double sll = c.xl2 * f2 + c.xl3 * f3 + c.xl4 * sinzf;
  const double sghl = c.xgh2 * f2 + c.xgh3 * f3 + c.xgh4 * sinzf;
  const double shll = c.xh2 * f2 + c.xh3 * f3;

  const double pe = ses + sel - c.peo;
  const double pinc = sis + sil - c.pinco;
  const double pl = sls + sll - c.plo;
  double pgh = sghs + sghl - c.pgho;
  const double ph = shs + shll - c.pho;

  inclp += pinc;
  ep += pe;
  const double sinip = std::sin(inclp), cosip = std::cos(inclp);
  // Lyddane choice on the perturbed inclination (the 2006 "gsfc" choice): 0.2 rad = 11.459 deg.
  if (inclp >= 0.2) {
    const double ph_sin = ph / sinip;
    pgh -= cosip * ph_sin;
    argpp += pgh;
    nodep += ph_sin;
    mp += pl;
  } else {
    // Lyddane modification for low inclination (no division by sin i).
    const double sinop = std::sin(nodep), cosop = std::cos(nodep);
    double alfdp = sinip * sinop;
    double betdp = sinip * cosop;
    const double dalf = ph * cosop + pinc * cosip * sinop;
    const double dbet = -ph * sinop + pinc * cosip * cosop;
    alfdp += dalf;
    betdp += dbet;
    nodep = std::fmod(nodep, kTwoPi);
    if (nodep < 0.0 && mode == Sgp4Mode::kAfspc) nodep += kTwoPi;
    double xls = mp + argpp + cosip * nodep;
    const double dls = pl + pgh - pinc * nodep * sinip;
    xls += dls;
    const double xnoh = nodep;
    nodep = std::atan2(alfdp, betdp);
    if (nodep < 0.0 && mode == Sgp4Mode::kAfspc) nodep += kTwoPi;
    if (std::fabs(xnoh - nodep) > kPi) nodep += (nodep < xnoh) ? kTwoPi : -kTwoPi;
    mp += pl;
    argpp = xls - mp - cosip * nodep;
  }
}

// Longer than the usual limit on purpose: a step-by-step transcription of the published dsinit
// (same variable names and order), so that it can be checked line by line against the paper.
void InitDeepSpace(const DeepSpaceCommon& d, double eccsq, double xpidot, Sgp4::Coefficients& c) {
  constexpr double q22 = 1.7891679e-6, q31 = 2.1460748e-6, q33 = 2.2123015e-7;
  constexpr double root22 = 1.7891679e-6, root44 = 7.3636953e-9, root54 = 2.1765803e-9;
  constexpr double root32 = 3.7393792e-7, root52 = 1.1428639e-7;

  const double cosim = d.cosim, sinim = d.sinim, inclm = c.inclo;
  double em = d.em, emsq = d.emsq;
  const double nm = d.nm;

  c.irez = 0;
  if (nm < 0.0052359877 && nm > 0.0034906585) c.irez = 1;       // 24-hour synchronous
  if (nm >= 8.26e-3 && nm <= 9.24e-3 && em >= 0.5) c.irez = 2;  // 12-hour, eccentric

  // Solar secular terms.
  const double ses = d.ss1 * kZns * d.ss5;
  const double sis = d.ss2 * kZns * (d.sz11 + d.sz13);
  const double sls = -kZns * d.ss3 * (d.sz1 + d.sz3 - 14.0 - 6.0 * emsq);
  const double sghs = d.ss4 * kZns * (d.sz31 + d.sz33 - 6.0);
  double shs = -kZns * d.ss2 * (d.sz21 + d.sz23);
  if (inclm < 5.2359877e-2 || inclm > kPi - 5.2359877e-2) shs = 0.0;
  if (sinim != 0.0) shs /= sinim;
  const double sgs = sghs - cosim * shs;

  // Lunar secular terms.
  c.dedt = ses + d.s1 * kZnl * d.s5;
  c.didt = sis + d.s2 * kZnl * (d.z11 + d.z13);
  c.dmdt = sls - kZnl * d.s3 * (d.z1 + d.z3 - 14.0 - 6.0 * emsq);
  const double sghl = d.s4 * kZnl * (d.z31 + d.z33 - 6.0);
  double shll = -kZnl * d.s2 * (d.z21 + d.z23);
  if (inclm < 5.2359877e-2 || inclm > kPi - 5.2359877e-2) shll = 0.0;
  c.domdt = sgs + sghl;
  c.dnodt = shs;
  if (sinim != 0.0) {
    c.domdt -= cosim / sinim * shll;
    c.dnodt += shll / sinim;
  }

  c.d2201 = c.d2211 = c.d3210 = c.d3222 = c.d4410 = c.d4422 = 0.0;
  c.d5220 = c.d5232 = c.d5421 = c.d5433 = 0.0;
  c.del1 = c.del2 = c.del3 = 0.0;
  c.xfact = c.xlamo = 0.0;
  if (c.irez == 0) return;

  const double theta = std::fmod(c.gsto, kTwoPi);  // tc = 0
  const double aonv = std::pow(nm / c.xke, kX2o3);

  if (c.irez == 2) {
    // Geopotential resonance for 12-hour orbits (evaluated at the epoch eccentricity).
    const double cosisq = cosim * cosim;
    em = c.ecco;
    emsq = eccsq;
    const double eoc = em * emsq;
    const double g201 = -0.306 - (em - 0.64) * 0.440;
    double g211, g310, g322, g410, g422, g520, g521, g532, g533;
    if (em <= 0.65) {
      g211 = 3.616 - 13.2470 * em + 16.2900 * emsq;
      g310 = -19.302 + 117.3900 * em - 228.4190 * emsq + 156.5910 * eoc;
      g322 = -18.9068 + 109.7927 * em - 214.6334 * emsq + 146.5816 * eoc;
      g410 = -41.122 + 242.6940 * em - 471.0940 * emsq + 313.9530 * eoc;
      g422 = -146.407 + 841.8800 * em - 1629.014 * emsq + 1083.4350 * eoc;
      g520 = -532.114 + 3017.977 * em - 5740.032 * emsq + 3708.2760 * eoc;
    } else {
      g211 = -72.099 + 331.819 * em - 508.738 * emsq + 266.724 * eoc;
      g310 = -346.844 + 1582.851 * em - 2415.925 * emsq + 1246.113 * eoc;
      g322 = -342.585 + 1554.908 * em - 2366.899 * emsq + 1215.972 * eoc;
      g410 = -1052.797 + 4758.686 * em - 7193.992 * emsq + 3651.957 * eoc;
      g422 = -3581.690 + 16178.110 * em - 24462.770 * emsq + 12422.520 * eoc;
      if (em > 0.715)
        g520 = -5149.66 + 29936.92 * em - 54087.36 * emsq + 31324.56 * eoc;
      else
        g520 = 1464.74 - 4664.75 * em + 3763.64 * emsq;
    }
    if (em < 0.7) {
      g533 = -919.22770 + 4988.6100 * em - 9064.7700 * emsq + 5542.21 * eoc;
      g521 = -822.71072 + 4568.6173 * em - 8491.4146 * emsq + 5337.524 * eoc;
      g532 = -853.66600 + 4690.2500 * em - 8624.7700 * emsq + 5341.4 * eoc;
    } else {
      g533 = -37995.780 + 161616.52 * em - 229838.20 * emsq + 109377.94 * eoc;
      g521 = -51752.104 + 218913.95 * em - 309468.16 * emsq + 146349.42 * eoc;
      g532 = -40023.880 + 170470.89 * em - 242699.48 * emsq + 115605.82 * eoc;
    }
    const double sini2 = sinim * sinim;
    const double f220 = 0.75 * (1.0 + 2.0 * cosim + cosisq);
    const double f221 = 1.5 * sini2;
    const double f321 = 1.875 * sinim * (1.0 - 2.0 * cosim - 3.0 * cosisq);
    const double f322 = -1.875 * sinim * (1.0 + 2.0 * cosim - 3.0 * cosisq);
    const double f441 = 35.0 * sini2 * f220;
    const double f442 = 39.3750 * sini2 * sini2;
    const double f522 = 9.84375 * sinim *
                        (sini2 * (1.0 - 2.0 * cosim - 5.0 * cosisq) +
                         0.33333333 * (-2.0 + 4.0 * cosim + 6.0 * cosisq));
    const double f523 = sinim * (4.92187512 * sini2 * (-2.0 - 4.0 * cosim + 10.0 * cosisq) +
                                 6.56250012 * (1.0 + 2.0 * cosim - 3.0 * cosisq));
    const double f542 =
        29.53125 * sinim * (2.0 - 8.0 * cosim + cosisq * (-12.0 + 8.0 * cosim + 10.0 * cosisq));
    const double f543 =
        29.53125 * sinim * (-2.0 - 8.0 * cosim + cosisq * (12.0 + 8.0 * cosim - 10.0 * cosisq));
    const double xno2 = nm * nm;
    const double ainv2 = aonv * aonv;
    double temp1 = 3.0 * xno2 * ainv2;
    double temp = temp1 * root22;
    c.d2201 = temp * f220 * g201;
    c.d2211 = temp * f221 * g211;
    temp1 *= aonv;
    temp = temp1 * root32;
    c.d3210 = temp * f321 * g310;
    c.d3222 = temp * f322 * g322;
    temp1 *= aonv;
    temp = 2.0 * temp1 * root44;
    c.d4410 = temp * f441 * g410;
    c.d4422 = temp * f442 * g422;
    temp1 *= aonv;
    temp = temp1 * root52;
    c.d5220 = temp * f522 * g520;
    c.d5232 = temp * f523 * g532;
    temp = 2.0 * temp1 * root54;
    c.d5421 = temp * f542 * g521;
    c.d5433 = temp * f543 * g533;
    c.xlamo = std::fmod(c.mo + c.nodeo + c.nodeo - theta - theta, kTwoPi);
    c.xfact = c.mdot + c.dmdt + 2.0 * (c.nodedot + c.dnodt - kRptim) - c.no_unkozai;
  }
  if (c.irez == 1) {
    // Synchronous (24-hour) resonance.
    const double g200 = 1.0 + emsq * (-2.5 + 0.8125 * emsq);
    const double g310 = 1.0 + 2.0 * emsq;
    const double g300 = 1.0 + emsq * (-6.0 + 6.60937 * emsq);
    const double f220 = 0.75 * (1.0 + cosim) * (1.0 + cosim);
    const double f311 = 0.9375 * sinim * sinim * (1.0 + 3.0 * cosim) - 0.75 * (1.0 + cosim);
    double f330 = 1.0 + cosim;
    f330 = 1.875 * f330 * f330 * f330;
    const double del1 = 3.0 * nm * nm * aonv * aonv;
    c.del2 = 2.0 * del1 * f220 * g200 * q22;
    c.del3 = 3.0 * del1 * f330 * g300 * q33 * aonv;
    c.del1 = del1 * f311 * g310 * q31 * aonv;
    c.xlamo = std::fmod(c.mo + c.nodeo + c.argpo - theta, kTwoPi);
    c.xfact = c.mdot + xpidot - kRptim + c.dmdt + c.domdt + c.dnodt - c.no_unkozai;
  }
}

void ApplyDeepSpaceSecular(const Sgp4::Coefficients& c, double t, double& em, double& argpm,
                           double& inclm, double& mm, double& nodem, double& nm) {
  constexpr double fasx2 = 0.13130908, fasx4 = 2.8843198, fasx6 = 0.37448087;
  constexpr double g22 = 5.7686396, g32 = 0.95240898, g44 = 1.8014998, g52 = 1.0508330,
                   g54 = 4.4108898;
  constexpr double stepp = 720.0, stepn = -720.0, step2 = 259200.0;

  const double theta = std::fmod(c.gsto + t * kRptim, kTwoPi);
  em += c.dedt * t;
  inclm += c.didt * t;
  argpm += c.domdt * t;
  nodem += c.dnodt * t;
  mm += c.dmdt * t;
  if (c.irez == 0) return;

  // Euler-Maclaurin integration of the resonance terms in 720-minute steps from the epoch.
  double atime = 0.0, xni = c.no_unkozai, xli = c.xlamo;
  const double delt = t > 0.0 ? stepp : stepn;
  double xndt = 0.0, xldot = 0.0, xnddt = 0.0, ft = 0.0;
  for (;;) {
    if (c.irez != 2) {
      xndt = c.del1 * std::sin(xli - fasx2) + c.del2 * std::sin(2.0 * (xli - fasx4)) +
             c.del3 * std::sin(3.0 * (xli - fasx6));
      xldot = xni + c.xfact;
      xnddt = c.del1 * std::cos(xli - fasx2) + 2.0 * c.del2 * std::cos(2.0 * (xli - fasx4)) +
              3.0 * c.del3 * std::cos(3.0 * (xli - fasx6));
      xnddt *= xldot;
    } else {
      const double xomi = c.argpo + c.argpdot * atime;
      const double x2omi = xomi + xomi;
      const double x2li = xli + xli;
      xndt = c.d2201 * std::sin(x2omi + xli - g22) + c.d2211 * std::sin(xli - g22) +
             c.d3210 * std::sin(xomi + xli - g32) + c.d3222 * std::sin(-xomi + xli - g32) +
             c.d4410 * std::sin(x2omi + x2li - g44) + c.d4422 * std::sin(x2li - g44) +
             c.d5220 * std::sin(xomi + xli - g52) + c.d5232 * std::sin(-xomi + xli - g52) +
             c.d5421 * std::sin(xomi + x2li - g54) + c.d5433 * std::sin(-xomi + x2li - g54);
      xldot = xni + c.xfact;
      xnddt =
          c.d2201 * std::cos(x2omi + xli - g22) + c.d2211 * std::cos(xli - g22) +
          c.d3210 * std::cos(xomi + xli - g32) + c.d3222 * std::cos(-xomi + xli - g32) +
          c.d5220 * std::cos(xomi + xli - g52) + c.d5232 * std::cos(-xomi + xli - g52) +
          2.0 * (c.d4410 * std::cos(x2omi + x2li - g44) + c.d4422 * std::cos(x2li - g44) +
                 c.d5421 * std::cos(xomi + x2li - g54) + c.d5433 * std::cos(-xomi + x2li - g54));
      xnddt *= xldot;
    }
    if (std::fabs(t - atime) < stepp) {
      ft = t - atime;
      break;
    }
    xli += xldot * delt + xndt * step2;
    xni += xndt * delt + xnddt * step2;
    atime += delt;
  }
  nm = xni + xndt * ft + xnddt * ft * ft * 0.5;
  const double xl = xli + xldot * ft + xndt * ft * ft * 0.5;
  if (c.irez != 1)
    mm = xl - 2.0 * nodem + 2.0 * theta;
  else
    mm = xl - nodem - argpm + theta;
  // nm = no + dndt with dndt = nm - no: kept as in the published code for identical rounding.
  const double dndt = nm - c.no_unkozai;
  nm = c.no_unkozai + dndt;
}

}  // namespace magcal::orbit::detail
