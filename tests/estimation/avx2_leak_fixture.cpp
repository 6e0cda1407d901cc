// A function of external linkage with AVX2 code: what tools/check_avx2_symbols.py must refuse
// (the test avx2_kernel_symbols_detects_leak). Never linked into anything.
#include <immintrin.h>

extern "C" __attribute__((target("avx2"))) void MagcalAvx2LeakFixture(double* x) {
  _mm256_storeu_pd(x, _mm256_add_pd(_mm256_loadu_pd(x), _mm256_loadu_pd(x)));
}
