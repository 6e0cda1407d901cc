#include "magcal/field/spherical_harmonics.h"

#include <array>
#include <cmath>

namespace magcal::field {
namespace {

// Recursion constants up to kMaxDegree (immutable, built once).
struct Constants {
  // For m <= n: alpha = (2n-1)/sqrt(n^2-m^2), beta = sqrt((n-1)^2-m^2)/sqrt(n^2-m^2) (n > m),
  // root = sqrt(n^2 - m^2).
  std::array<double, NumPacked(kMaxDegree)> alpha{}, beta{}, root{};
  // sectoral[m] = sqrt((2m-1)/(2m)) for m >= 2; m0_dtheta[n] = sqrt(n(n+1)/2).
  std::array<double, kMaxDegree + 1> sectoral{}, m0_dtheta{};
  Constants() {
    for (int n = 1; n <= kMaxDegree; ++n) {
      m0_dtheta[n] = std::sqrt(0.5 * n * (n + 1));
      for (int m = 0; m <= n; ++m) {
        const int k = PackedIndex(n, m);
        root[k] = std::sqrt(double(n * n - m * m));
        if (n > m) {
          alpha[k] = (2.0 * n - 1.0) / root[k];
          beta[k] = std::sqrt(double((n - 1) * (n - 1) - m * m)) / root[k];
        }
      }
    }
    for (int m = 2; m <= kMaxDegree; ++m) sectoral[m] = std::sqrt((2.0 * m - 1.0) / (2.0 * m));
  }
};

const Constants& K() {
  static const Constants k;
  return k;
}

template <bool kRates>
void Synthesize(const CoefficientView& c, const CoefficientView* rate, double a_km,
                const SynthesisPoint& p, Eigen::Vector3d* b, Eigen::Vector3d* bdot) {
  const Constants& k = K();
  const int nmax = kRates ? std::max(c.degree, rate->degree) : c.degree;
  const double t = p.sin_lat;  // cos(theta)
  const double s = p.cos_lat;  // sin(theta)
  // rp[n] = (a/r)^(n+2)
  std::array<double, kMaxDegree + 1> rp;
  const double ratio = a_km / p.radius_km;
  rp[0] = ratio * ratio;
  for (int n = 1; n <= nmax; ++n) rp[n] = rp[n - 1] * ratio;

  double x = 0, y = 0, z = 0, xd = 0, yd = 0, zd = 0;
  const double* g = c.g;
  const double* h = c.h;
  const double* gd = kRates ? rate->g : nullptr;
  const double* hd = kRates ? rate->h : nullptr;
  const int nc = c.degree;
  const int nr = kRates ? rate->degree : 0;

  // m = 0: P_n^0 by the recursion; Z from P, X from -sqrt(n(n+1)/2) P_n^1 in the m = 1 pass.
  {
    double p2 = 0.0, p1 = 1.0;  // P_{n-2}^0, P_{n-1}^0
    for (int n = 1; n <= nmax; ++n) {
      const int i = PackedIndex(n, 0);
      const double pn = (n == 1) ? t : k.alpha[i] * t * p1 - k.beta[i] * p2;
      p2 = p1;
      p1 = pn;
      const double w = rp[n] * (n + 1) * pn;
      if (n <= nc) z -= w * g[i];
      if (kRates && n <= nr) zd -= w * gd[i];
    }
  }
  // m >= 1: R_n^m = P_n^m / sin(theta).
  double cm = p.cos_lon, sm = p.sin_lon;  // cos(m lambda), sin(m lambda) for m = 1
  double rmm = 1.0;                       // R_m^m, R_1^1 = 1
  for (int m = 1; m <= nmax; ++m) {
    if (m >= 2) {
      rmm *= k.sectoral[m] * s;
      const double c_next = cm * p.cos_lon - sm * p.sin_lon;
      sm = sm * p.cos_lon + cm * p.sin_lon;
      cm = c_next;
    }
    double r2 = 0.0, r1 = 0.0;  // R_{n-2}^m, R_{n-1}^m
    for (int n = m; n <= nmax; ++n) {
      const int i = PackedIndex(n, m);
      const double rn = (n == m) ? rmm : k.alpha[i] * t * r1 - k.beta[i] * r2;
      const double dp = n * t * rn - k.root[i] * r1;  // dP_n^m / dtheta
      const double pn = s * rn;                       // P_n^m
      r2 = r1;
      r1 = rn;
      const double w = rp[n];
      if (n <= nc) {
        const double gc = g[i] * cm + h[i] * sm;
        const double gs = g[i] * sm - h[i] * cm;
        x += w * gc * dp;
        y += w * m * gs * rn;
        z -= w * (n + 1) * gc * pn;
      }
      if (kRates && n <= nr) {
        const double gc = gd[i] * cm + hd[i] * sm;
        const double gs = gd[i] * sm - hd[i] * cm;
        xd += w * gc * dp;
        yd += w * m * gs * rn;
        zd -= w * (n + 1) * gc * pn;
      }
      if (m == 1) {
        // dP_n^0/dtheta = -sqrt(n(n+1)/2) P_n^1.
        const int i0 = PackedIndex(n, 0);
        const double dp0 = -k.m0_dtheta[n] * pn;
        if (n <= nc) x += w * g[i0] * dp0;
        if (kRates && n <= nr) xd += w * gd[i0] * dp0;
      }
    }
  }
  *b = {x, y, z};
  if (kRates) *bdot = {xd, yd, zd};
}

}  // namespace

void SynthesizeNed(const CoefficientView& c, const CoefficientView* rate,
                   double reference_radius_km, const SynthesisPoint& p, Eigen::Vector3d* b_ned_nT,
                   Eigen::Vector3d* bdot_ned_nT_per_yr) {
  if (rate != nullptr && bdot_ned_nT_per_yr != nullptr) {
    Synthesize<true>(c, rate, reference_radius_km, p, b_ned_nT, bdot_ned_nT_per_yr);
  } else {
    Synthesize<false>(c, nullptr, reference_radius_km, p, b_ned_nT, nullptr);
    if (bdot_ned_nT_per_yr != nullptr) bdot_ned_nT_per_yr->setZero();
  }
}

double SynthesizePotential(const CoefficientView& c, double a_km, const SynthesisPoint& p) {
  const Constants& k = K();
  const double t = p.sin_lat, s = p.cos_lat;
  const double ratio = a_km / p.radius_km;
  std::array<double, kMaxDegree + 1> rp;  // (a/r)^(n+1)
  rp[0] = ratio;
  for (int n = 1; n <= c.degree; ++n) rp[n] = rp[n - 1] * ratio;
  double v = 0.0;
  double p2 = 0.0, p1 = 1.0;
  for (int n = 1; n <= c.degree; ++n) {
    const int i = PackedIndex(n, 0);
    const double pn = (n == 1) ? t : k.alpha[i] * t * p1 - k.beta[i] * p2;
    p2 = p1;
    p1 = pn;
    v += rp[n] * c.g[i] * pn;
  }
  double rmm = 1.0;
  for (int m = 1; m <= c.degree; ++m) {
    if (m >= 2) rmm *= k.sectoral[m] * s;
    const double cm = std::cos(m * std::atan2(p.sin_lon, p.cos_lon));
    const double sm = std::sin(m * std::atan2(p.sin_lon, p.cos_lon));
    double r2 = 0.0, r1 = 0.0;
    for (int n = m; n <= c.degree; ++n) {
      const int i = PackedIndex(n, m);
      const double rn = (n == m) ? rmm : k.alpha[i] * t * r1 - k.beta[i] * r2;
      r2 = r1;
      r1 = rn;
      v += rp[n] * (c.g[i] * cm + c.h[i] * sm) * s * rn;
    }
  }
  return a_km * v;
}

}  // namespace magcal::field
