// SHA-256 (FIPS 180-4), self-contained: the x86 SHA extensions when the CPU has them (chosen at
// run time, so the portable build uses them too), else portable C++. No library to load at
// start-up and none for a find_package(magcal) consumer to find.
#include "magcal/io/sha256.h"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "magcal/core/error.h"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <immintrin.h>
#define MAGCAL_SHA256_X86 1
#endif

namespace magcal::io {
namespace {

constexpr std::uint32_t kRound[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

inline std::uint32_t Rotr(std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

inline std::uint32_t LoadBigEndian(const unsigned char* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

void CompressPortable(std::uint32_t* state, const unsigned char* data, std::size_t blocks) {
  std::uint32_t w[64];
  for (; blocks > 0; --blocks, data += 64) {
    for (int t = 0; t < 16; ++t) w[t] = LoadBigEndian(data + 4 * t);
    for (int t = 16; t < 64; ++t) {
      const std::uint32_t s0 = Rotr(w[t - 15], 7) ^ Rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
      const std::uint32_t s1 = Rotr(w[t - 2], 17) ^ Rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
      w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    std::uint32_t a = state[0], b = state[1], c = state[2], d = state[3];
    std::uint32_t e = state[4], f = state[5], g = state[6], h = state[7];
    for (int t = 0; t < 64; ++t) {
      const std::uint32_t t1 =
          h + (Rotr(e, 6) ^ Rotr(e, 11) ^ Rotr(e, 25)) + ((e & f) ^ (~e & g)) + kRound[t] + w[t];
      const std::uint32_t t2 = (Rotr(a, 2) ^ Rotr(a, 13) ^ Rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      h = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    state[0] += a;
    state[1] += b;
    state[2] += c;
    state[3] += d;
    state[4] += e;
    state[5] += f;
    state[6] += g;
    state[7] += h;
  }
}

#ifdef MAGCAL_SHA256_X86
// Intel SHA extensions: four rounds per pair of sha256rnds2, the message schedule by
// sha256msg1/sha256msg2. The state is kept as ABEF / CDGH as the instructions want it.
__attribute__((target("sha,sse4.1,ssse3"))) void CompressShaNi(std::uint32_t* state,
                                                             const unsigned char* data,
                                                             std::size_t blocks) {
  const __m128i kSwap = _mm_set_epi64x(0x0c0d0e0f08090a0bULL, 0x0405060700010203ULL);
  __m128i tmp = _mm_shuffle_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(state)), 0xB1);
  __m128i s1 = _mm_shuffle_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(state + 4)), 0x1B);
  __m128i s0 = _mm_alignr_epi8(tmp, s1, 8);  // ABEF
  s1 = _mm_blend_epi16(s1, tmp, 0xF0);       // CDGH
  for (; blocks > 0; --blocks, data += 64) {
    const __m128i save0 = s0, save1 = s1;
    __m128i m[4];
    for (int g = 0; g < 16; ++g) {
      __m128i w;
      if (g < 4) {
        w = _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(data + 16 * g)),
                             kSwap);
      } else {
        __m128i t = _mm_sha256msg1_epu32(m[(g - 4) & 3], m[(g - 3) & 3]);
        t = _mm_add_epi32(t, _mm_alignr_epi8(m[(g - 1) & 3], m[(g - 2) & 3], 4));
        w = _mm_sha256msg2_epu32(t, m[(g - 1) & 3]);
      }
      m[g & 3] = w;
      __m128i k = _mm_add_epi32(w, _mm_loadu_si128(reinterpret_cast<const __m128i*>(kRound + 4 * g)));
      s1 = _mm_sha256rnds2_epu32(s1, s0, k);
      k = _mm_shuffle_epi32(k, 0x0E);
      s0 = _mm_sha256rnds2_epu32(s0, s1, k);
    }
    s0 = _mm_add_epi32(s0, save0);
    s1 = _mm_add_epi32(s1, save1);
  }
  tmp = _mm_shuffle_epi32(s0, 0x1B);    // FEBA
  s1 = _mm_shuffle_epi32(s1, 0xB1);     // DCHG
  s0 = _mm_blend_epi16(tmp, s1, 0xF0);  // DCBA
  s1 = _mm_alignr_epi8(s1, tmp, 8);     // HGFE
  _mm_storeu_si128(reinterpret_cast<__m128i*>(state), s0);
  _mm_storeu_si128(reinterpret_cast<__m128i*>(state + 4), s1);
}

bool CpuHasShaNi() {
  unsigned a = 0, b = 0, c = 0, d = 0;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
  const bool ssse3 = (c >> 9) & 1u, sse41 = (c >> 19) & 1u;
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return false;
  return ssse3 && sse41 && ((b >> 29) & 1u);
}
#endif

using CompressFn = void (*)(std::uint32_t*, const unsigned char*, std::size_t);

CompressFn ChooseCompress() {
#ifdef MAGCAL_SHA256_X86
  if (CpuHasShaNi()) return CompressShaNi;
#endif
  return CompressPortable;
}

}  // namespace

struct Sha256::Impl {
  std::uint32_t state[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                            0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  unsigned char pending[64];
  std::size_t pending_bytes = 0;
  std::uint64_t total_bytes = 0;
  bool final = false;
  CompressFn compress = ChooseCompress();
};

Sha256::Sha256(Implementation implementation) : impl_(std::make_unique<Impl>()) {
  if (implementation == Implementation::kPortable) impl_->compress = CompressPortable;
}

Sha256::~Sha256() = default;

void Sha256::Update(std::string_view bytes) {
  Impl& s = *impl_;
  if (s.final) throw std::logic_error("Sha256::Update after FinalHex");
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t n = bytes.size();
  s.total_bytes += n;
  if (s.pending_bytes > 0) {
    const std::size_t take = std::min(n, 64 - s.pending_bytes);
    std::memcpy(s.pending + s.pending_bytes, p, take);
    s.pending_bytes += take;
    p += take;
    n -= take;
    if (s.pending_bytes < 64) return;
    s.compress(s.state, s.pending, 1);
    s.pending_bytes = 0;
  }
  if (n >= 64) {
    s.compress(s.state, p, n / 64);
    p += n / 64 * 64;
    n %= 64;
  }
  std::memcpy(s.pending, p, n);
  s.pending_bytes = n;
}

std::string Sha256::FinalHex() {
  Impl& s = *impl_;
  if (s.final) throw std::logic_error("Sha256::FinalHex called twice");
  const std::uint64_t bits = s.total_bytes * 8;
  unsigned char tail[128] = {0};
  std::memcpy(tail, s.pending, s.pending_bytes);
  tail[s.pending_bytes] = 0x80;
  const std::size_t len = s.pending_bytes + 9 <= 64 ? 64 : 128;
  for (int i = 0; i < 8; ++i) tail[len - 1 - i] = static_cast<unsigned char>(bits >> (8 * i));
  s.compress(s.state, tail, len / 64);
  s.final = true;
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(64);
  for (std::uint32_t w : s.state) {
    for (int shift = 28; shift >= 0; shift -= 4) out.push_back(kHex[(w >> shift) & 15]);
  }
  return out;
}

std::string Sha256HexOfFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(std::string("cannot open: ") + std::strerror(errno), path);
  Sha256 h;
  std::vector<char> buf(1 << 20);
  std::size_t got = 0;
  while ((got = std::fread(buf.data(), 1, buf.size(), f)) > 0) h.Update({buf.data(), got});
  const bool err = std::ferror(f) != 0;
  std::fclose(f);
  if (err) throw InputError("read error while computing the checksum", path);
  return h.FinalHex();
}

}  // namespace magcal::io
