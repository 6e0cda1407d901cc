#include "magcal/io/fixed_number.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>

namespace magcal::io {
namespace {

constexpr std::uint64_t kPow10[13] = {
    1,        10,        100,        1000,        10000,        100000,       1000000,
    10000000, 100000000, 1000000000, 10000000000, 100000000000, 1000000000000};

// Round half to even of |v| × 10^decimals, where |v| = m × 2^e with e < 0; false if it does not
// fit 64 bits.
bool ScaledRounded(std::uint64_t m, int e, std::uint64_t pow10, std::uint64_t* q) {
  __extension__ typedef unsigned __int128 U128;
  const U128 n = static_cast<U128>(m) * pow10;  // < 2^53 × 10^12 < 2^93
  const int s = -e;
  if (s >= 128) {  // 2^(s-1) > n: below half a unit of the last decimal
    *q = 0;
    return true;
  }
  U128 whole = n >> s;
  const U128 rest = n - (whole << s);
  const U128 half = static_cast<U128>(1) << (s - 1);
  if (rest > half || (rest == half && (whole & 1) != 0)) ++whole;
  if ((whole >> 64) != 0) return false;
  *q = static_cast<std::uint64_t>(whole);
  return true;
}

// `whole`, then D decimals of `frac` (< 10^D) at `p`: "123.045" for (123, 45) and D = 3. One
// function per D, so that the divisions are by constants.
template <std::size_t D>
char* PrintScaled(char* p, std::uint64_t whole, std::uint64_t frac) {
  p = std::to_chars(p, p + 24, whole).ptr;
  if constexpr (D > 0) {
    *p++ = '.';
    for (std::size_t i = D; i-- > 0;) {
      p[i] = static_cast<char>('0' + frac % 10);
      frac /= 10;
    }
    p += D;
  }
  return p;
}

using Printer = char* (*)(char*, std::uint64_t, std::uint64_t);
template <std::size_t... D>
constexpr std::array<Printer, sizeof...(D)> MakePrinters(std::index_sequence<D...>) {
  return {&PrintScaled<D>...};
}
constexpr std::array<Printer, 13> kPrinters = MakePrinters(std::make_index_sequence<13>{});

// AppendNumber's text at `p`: to_chars fixed in 64 bytes, else its shortest form; "nan" for a
// value that is not finite.
char* WriteToChars(char* p, double v, int decimals) {
  if (!std::isfinite(v)) return std::copy_n("nan", 3, p);
  char* const end = p + kFixedNumberMaxChars;
  std::to_chars_result r = decimals < 0
                               ? std::to_chars(p, end, v)
                               : std::to_chars(p, end, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) r = std::to_chars(p, end, v);
  return r.ptr;
}

}  // namespace

void AppendFixed(std::string* out, double v, int decimals) {
  char buf[kFixedNumberMaxChars];
  out->append(buf, WriteFixed(buf, v, decimals));
}

char* WriteFixed(char* p, double v, int decimals) {
  if (decimals < 0 || decimals > 12) return WriteToChars(p, v, decimals);
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  const bool negative = (bits >> 63) != 0;
  const int exponent_field = static_cast<int>((bits >> 52) & 0x7ff);
  std::uint64_t m = bits & ((std::uint64_t{1} << 52) - 1);
  int e = -1074;  // subnormal (or zero)
  if (exponent_field != 0) {
    if (exponent_field == 0x7ff) return WriteToChars(p, v, decimals);  // inf, NaN
    m |= std::uint64_t{1} << 52;
    e = exponent_field - 1075;
  }
  if (e >= 0) return WriteToChars(p, v, decimals);  // |v| >= 2^52
  const auto d = static_cast<std::size_t>(decimals);
  const std::uint64_t pow10 = kPow10[d];
  const int s = -e;
  std::uint64_t whole = 0, frac = 0;
  std::uint64_t n = 0;
  if (s < 64 && !__builtin_mul_overflow(m & ((std::uint64_t{1} << s) - 1), pow10, &n)) {
    // The common case in 64 bits: |v| = whole + f, f × 10^d = n × 2^-s, rounded half to even
    // (the parity of the last digit printed: of frac, or of whole without decimals).
    whole = m >> s;
    frac = n >> s;
    const std::uint64_t rest = n & ((std::uint64_t{1} << s) - 1);
    const std::uint64_t half = std::uint64_t{1} << (s - 1);
    const std::uint64_t last = d == 0 ? whole : frac;
    if (rest > half || (rest == half && (last & 1) != 0)) {
      if (d == 0) {
        ++whole;
      } else if (++frac == pow10) {
        ++whole;
        frac = 0;
      }
    }
  } else {
    std::uint64_t q = 0;
    if (!ScaledRounded(m, e, pow10, &q)) return WriteToChars(p, v, decimals);
    whole = q / pow10;
    frac = q % pow10;
  }
  if (negative) *p++ = '-';  // also for -0 and what rounds to 0, as to_chars writes
  return kPrinters[d](p, whole, frac);
}

}  // namespace magcal::io
