#include "normal_equations_avx2.h"

// No Eigen and no magcal header with Eigen types in this file (see the header for why).
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define MAGCAL_HAVE_AVX2_KERNEL 1
#include <immintrin.h>
#else
#define MAGCAL_HAVE_AVX2_KERNEL 0
#endif

namespace magcal::estimation_detail {

#if MAGCAL_HAVE_AVX2_KERNEL

// Every function below that runs AVX2 code has this attribute and internal linkage.
#define MAGCAL_AVX2 __attribute__((target("avx2,fma")))

namespace {

// The parameter order of SensorModel::Pack (normal_equations.cpp checks it with static_asserts).
constexpr int kA = 0, kB = 1, kC = 2, kRho = 3, kPhi = 4, kLambda = 5, kBiasX = 6, kFirstS = 9;

// Samples per block: the (p + 1) columns of the block (≤ 24 KB for p + 1 ≤ 24) stay in L1.
constexpr int kRows = 128;
// Columns per tile of the rank update (3×3 tiles: 9 accumulators + 3 + 1 operands of 16 ymm).
constexpr int kTile = 3;

/// Block-local arrays, one kRows-long row each (structure of arrays).
struct Scratch {
  int k = 0, cols = 0;  // channels; columns of the block incl. padding (multiple of kTile)
  std::vector<double> buf;
  double *x[3], *z[3], *v[3], *w[3], *norm, *r, *sw, *row1, *row2, *u, *block, *gram;
  Scratch(int num_channels, int num_cols) : k(num_channels), cols(num_cols) {
    const std::size_t rows = kRows;
    buf.assign(rows * (17 + static_cast<std::size_t>(k) + static_cast<std::size_t>(cols)) +
                   static_cast<std::size_t>(cols) * static_cast<std::size_t>(cols),
               0.0);
    double* p = buf.data();
    auto take = [&](std::size_t count) {
      double* q = p;
      p += count;
      return q;
    };
    for (auto* arr : {x, z, v, w}) {
      for (int a = 0; a < 3; ++a) arr[a] = take(rows);
    }
    norm = take(rows);
    r = take(rows);
    sw = take(rows);
    row1 = take(rows);
    row2 = take(rows);
    u = take(rows * static_cast<std::size_t>(k));
    block = take(rows * static_cast<std::size_t>(cols));
    gram = take(static_cast<std::size_t>(cols) * static_cast<std::size_t>(cols));
  }
  double* Col(int j) { return block + static_cast<std::ptrdiff_t>(j) * kRows; }
  double* U(int c) { return u + static_cast<std::ptrdiff_t>(c) * kRows; }
};

bool Uses(const RawAccumulation& in, std::ptrdiff_t j) {
  return in.selection_block_length == 0 ||
         static_cast<int>(((j + in.selection_offset) / in.selection_block_length) % 2) ==
             in.selection_parity;
}

/// Copies samples [b0, b0 + cnt) into the block rows (zeros up to cnt4, a multiple of 4).
MAGCAL_AVX2 void Gather(const RawAccumulation& in, std::ptrdiff_t b0, int cnt, int cnt4,
                        Scratch* s) {
  const int k = in.num_channels;
  for (int a = 0; a < 3; ++a) {
    const double* src = in.raw_nT + a * in.raw_axis_stride + b0 * in.raw_sample_stride;
    double* __restrict dst = s->x[a];
    for (int j = 0; j < cnt; ++j) dst[j] = src[j * in.raw_sample_stride];
    for (int j = cnt; j < cnt4; ++j) dst[j] = 0.0;
  }
  for (int ch = 0; ch < k; ++ch) {
    const double* src = in.aux + ch * in.aux_channel_stride + b0 * in.aux_sample_stride;
    double* __restrict dst = s->U(ch);
    for (int j = 0; j < cnt; ++j) dst[j] = src[j * in.aux_sample_stride];
    for (int j = cnt; j < cnt4; ++j) dst[j] = 0.0;
  }
}

/// z = x − b − S·u, v = A·z, |v| and r = |v| − reference over the block.
MAGCAL_AVX2 void Residuals(const RawAccumulation& in, std::ptrdiff_t b0, int cnt, int cnt4,
                           Scratch* s) {
  const int k = in.num_channels;
  for (int a = 0; a < 3; ++a) {
    double* __restrict z = s->z[a];
    const double* __restrict x = s->x[a];
    const double bias = in.bias_nT[a];
    for (int j = 0; j < cnt4; ++j) z[j] = x[j] - bias;
    for (int ch = 0; ch < k; ++ch) {
      const double sa = in.s_nT_per_unit[3 * ch + a];
      const double* __restrict u = s->U(ch);
      for (int j = 0; j < cnt4; ++j) z[j] -= sa * u[j];
    }
  }
  const double* m = in.correction;  // column-major: A(i, j) = m[i + 3j]
  const double* __restrict z0 = s->z[0];
  const double* __restrict z1 = s->z[1];
  const double* __restrict z2 = s->z[2];
  double* __restrict v0 = s->v[0];
  double* __restrict v1 = s->v[1];
  double* __restrict v2 = s->v[2];
  double* __restrict norm = s->norm;
  double* __restrict r = s->r;
  for (int j = 0; j < cnt4; ++j) {
    v0[j] = m[0] * z0[j] + m[3] * z1[j] + m[6] * z2[j];
    v1[j] = m[1] * z0[j] + m[4] * z1[j] + m[7] * z2[j];
    v2[j] = m[2] * z0[j] + m[5] * z1[j] + m[8] * z2[j];
    norm[j] = std::sqrt(v0[j] * v0[j] + v1[j] * v1[j] + v2[j] * v2[j]);
  }
  if (in.ref_nT != nullptr) {
    const double* ref = in.ref_nT + b0 * in.ref_stride;
    for (int j = 0; j < cnt; ++j) r[j] = norm[j] - ref[j * in.ref_stride];
  } else {
    for (int j = 0; j < cnt; ++j) r[j] = norm[j] - in.reference_nT;
  }
}

/// Loss, selection and non-finite residuals per sample: the weights √ρ' (0 for unused samples)
/// and the sums. Unused, non-finite and padding samples get v = 0, |v| = 1, r = 0, so that every
/// block column is exactly 0 there.
MAGCAL_AVX2 void Weights(const RawAccumulation& in, std::ptrdiff_t b0, int cnt, int cnt4,
                         Scratch* s, RawNormalEquations* out) {
  for (int j = 0; j < cnt4; ++j) {
    bool used = j < cnt && Uses(in, b0 + j);
    const double rj = used ? s->r[j] : 0.0;
    if (used && (!std::isfinite(rj) || !(s->norm[j] > 0))) {
      out->finite = false;
      used = false;
    }
    if (!used) {
      s->sw[j] = 0.0;
      s->r[j] = 0.0;
      s->norm[j] = 1.0;
      for (int a = 0; a < 3; ++a) s->v[a][j] = 0.0;
      continue;
    }
    double rho = rj * rj, drho = 1.0;
    if (!in.squared_loss) in.evaluate_loss(in.loss_context, rj * rj, &rho, &drho);
    out->cost += 0.5 * rho;
    out->sum_weight += drho;
    out->sum_weighted_r2 += drho * rj * rj;
    ++out->count;
    s->sw[j] = std::sqrt(drho);
  }
}

/// The block columns √ρ'·∂r/∂x_j of the free parameters, and √ρ'·r as column p.
MAGCAL_AVX2 void Columns(const RawAccumulation& in, int cnt4, Scratch* s) {
  const double* m = in.correction;
  const double* __restrict v0 = s->v[0];
  const double* __restrict v1 = s->v[1];
  const double* __restrict v2 = s->v[2];
  const double* __restrict norm = s->norm;
  const double* __restrict sw = s->sw;
  double* __restrict w0 = s->w[0];
  double* __restrict w1 = s->w[1];
  double* __restrict w2 = s->w[2];
  double* __restrict row1 = s->row1;
  double* __restrict row2 = s->row2;
  const double sr = in.sin_rho, cr = in.cos_rho, sp = in.sin_phi, cp = in.cos_phi;
  const double sl = in.sin_lambda, cl = in.cos_lambda;
  for (int j = 0; j < cnt4; ++j) {  // w = Aᵀn, n = v/|v|
    const double n0 = v0[j] / norm[j], n1 = v1[j] / norm[j], n2 = v2[j] / norm[j];
    w0[j] = m[0] * n0 + m[1] * n1 + m[2] * n2;
    w1[j] = m[3] * n0 + m[4] * n1 + m[5] * n2;
    w2[j] = m[6] * n0 + m[7] * n1 + m[8] * n2;
    row1[j] = sr * v0[j] + cr * v1[j];
    row2[j] = sl * v0[j] + sp * cl * v1[j] + cp * cl * v2[j];
  }
  const int k = in.num_channels;
  const int np = kFirstS + 3 * k;
  const double* const w[3] = {w0, w1, w2};
  for (int jj = 0; jj < in.num_free; ++jj) {
    const int p = in.free[jj];
    double* __restrict col = s->Col(jj);
    if (p == kA) {
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j] * w0[j] * v0[j];
    } else if (p == kB) {
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j] * w1[j] * row1[j];
    } else if (p == kC) {
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j] * w2[j] * row2[j];
    } else if (p == kRho) {
      const double bb = in.b;
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j] * w1[j] * (bb * (cr * v0[j] - sr * v1[j]));
    } else if (p == kPhi) {
      const double cc = in.c;
      for (int j = 0; j < cnt4; ++j) {
        col[j] = -sw[j] * w2[j] * (cc * (cp * cl * v1[j] - sp * cl * v2[j]));
      }
    } else if (p == kLambda) {
      const double cc = in.c;
      for (int j = 0; j < cnt4; ++j) {
        col[j] = -sw[j] * w2[j] * (cc * (cl * v0[j] - sp * sl * v1[j] - cp * sl * v2[j]));
      }
    } else if (p >= kBiasX && p < kFirstS) {
      const double* __restrict wa = w[p - kBiasX];
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j] * wa[j];
    } else if (p >= kFirstS && p < np) {
      const double* __restrict wa = w[(p - kFirstS) % 3];
      const double* __restrict u = s->U((p - kFirstS) / 3);
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j] * wa[j] * u[j];
    } else {  // p == np, checked by AccumulateAvx2: the unknown constant reference R
      for (int j = 0; j < cnt4; ++j) col[j] = -sw[j];
    }
  }
  double* __restrict last = s->Col(in.num_free);
  const double* __restrict r = s->r;
  for (int j = 0; j < cnt4; ++j) last[j] = sw[j] * r[j];
}

MAGCAL_AVX2 inline double Sum(__m256d x) {
  const __m128d lo = _mm_add_pd(_mm256_castpd256_pd128(x), _mm256_extractf128_pd(x, 1));
  return _mm_cvtsd_f64(_mm_add_sd(lo, _mm_unpackhi_pd(lo, lo)));
}

/// gram(a, b) += Σ_j col_a[j]·col_b[j] for a in [a0, a0 + 3), b in [b0, b0 + 3), a ≥ b, over
/// rows [0, cnt4): nine dot products four rows at a time.
MAGCAL_AVX2 void Tile(Scratch* s, int a0, int b0, int cnt4) {
  const double* x0 = s->Col(a0);
  const double* x1 = s->Col(a0 + 1);
  const double* x2 = s->Col(a0 + 2);
  const double* y0 = s->Col(b0);
  const double* y1 = s->Col(b0 + 1);
  const double* y2 = s->Col(b0 + 2);
  __m256d c00 = _mm256_setzero_pd(), c01 = c00, c02 = c00, c10 = c00, c11 = c00, c12 = c00,
          c20 = c00, c21 = c00, c22 = c00;
  for (int j = 0; j < cnt4; j += 4) {
    const __m256d q0 = _mm256_loadu_pd(y0 + j), q1 = _mm256_loadu_pd(y1 + j),
                  q2 = _mm256_loadu_pd(y2 + j);
    __m256d p = _mm256_loadu_pd(x0 + j);
    c00 = _mm256_fmadd_pd(p, q0, c00);
    c01 = _mm256_fmadd_pd(p, q1, c01);
    c02 = _mm256_fmadd_pd(p, q2, c02);
    p = _mm256_loadu_pd(x1 + j);
    c10 = _mm256_fmadd_pd(p, q0, c10);
    c11 = _mm256_fmadd_pd(p, q1, c11);
    c12 = _mm256_fmadd_pd(p, q2, c12);
    p = _mm256_loadu_pd(x2 + j);
    c20 = _mm256_fmadd_pd(p, q0, c20);
    c21 = _mm256_fmadd_pd(p, q1, c21);
    c22 = _mm256_fmadd_pd(p, q2, c22);
  }
  const double sums[3][3] = {{Sum(c00), Sum(c01), Sum(c02)},
                             {Sum(c10), Sum(c11), Sum(c12)},
                             {Sum(c20), Sum(c21), Sum(c22)}};
  const std::ptrdiff_t ld = s->cols;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (a0 + i >= b0 + j) s->gram[(a0 + i) + (b0 + j) * ld] += sums[i][j];
    }
  }
}

MAGCAL_AVX2 void AccumulateBlocks(const RawAccumulation& in, Scratch* s, RawNormalEquations* out) {
  for (std::ptrdiff_t b0 = 0; b0 < in.n; b0 += kRows) {
    const int cnt = static_cast<int>(in.n - b0 < kRows ? in.n - b0 : kRows);
    const int cnt4 = (cnt + 3) & ~3;
    Gather(in, b0, cnt, cnt4, s);
    Residuals(in, b0, cnt, cnt4, s);
    Weights(in, b0, cnt, cnt4, s, out);
    if (!in.with_jacobian) continue;
    Columns(in, cnt4, s);
    for (int a0 = 0; a0 < s->cols; a0 += kTile) {
      for (int c0 = 0; c0 <= a0; c0 += kTile) Tile(s, a0, c0, cnt4);
    }
  }
}

}  // namespace

bool Avx2KernelSupported() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

void AccumulateAvx2(const RawAccumulation& in, RawNormalEquations* out) {
  if (!Avx2KernelSupported()) {
    throw std::logic_error("AccumulateAvx2: this CPU does not run AVX2 and FMA code");
  }
  const int p = in.num_free;
  const int np = kFirstS + 3 * in.num_channels;
  for (int jj = 0; jj < p; ++jj) {
    if (in.free[jj] < 0 || in.free[jj] > np) {
      throw std::logic_error("AccumulateAvx2: free index " + std::to_string(in.free[jj]) +
                             " is not a model parameter or the unknown reference");
    }
  }
  // Columns: p parameters, √ρ'·r, zero columns up to a multiple of the tile width.
  const int cols = (p + 1 + kTile - 1) / kTile * kTile;
  Scratch s(in.num_channels, cols);
  AccumulateBlocks(in, &s, out);
  if (!in.with_jacobian) return;
  for (int b = 0; b < p; ++b) {
    for (int a = b; a < p; ++a) out->jtj[a + b * p] += s.gram[a + b * cols];
    out->jtr[b] += s.gram[p + b * cols];
  }
}

#else  // no AVX2 kernel in this build

bool Avx2KernelSupported() { return false; }

void AccumulateAvx2(const RawAccumulation&, RawNormalEquations*) {
  throw std::logic_error("AccumulateAvx2: this build has no AVX2 kernel");
}

#endif

}  // namespace magcal::estimation_detail
