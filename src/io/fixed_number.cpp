#include "magcal/io/fixed_number.h"

#include <charconv>
#include <cstdint>
#include <cstring>

#include "magcal/io/csv_writer.h"

namespace magcal::io {
namespace {

constexpr std::uint64_t kPow10[13] = {1,           10,           100,           1000,
                                      10000,       100000,       1000000,       10000000,
                                      100000000,   1000000000,   10000000000,   100000000000,
                                      1000000000000};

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

}  // namespace

void AppendFixed(std::string* out, double v, int decimals) {
  if (decimals < 0 || decimals > 12) return AppendNumber(out, v, decimals);
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  const bool negative = (bits >> 63) != 0;
  const int exponent_field = static_cast<int>((bits >> 52) & 0x7ff);
  std::uint64_t m = bits & ((std::uint64_t{1} << 52) - 1);
  int e = -1074;  // subnormal (or zero)
  if (exponent_field != 0) {
    if (exponent_field == 0x7ff) return AppendNumber(out, v, decimals);  // inf, NaN
    m |= std::uint64_t{1} << 52;
    e = exponent_field - 1075;
  }
  const std::uint64_t pow10 = kPow10[decimals];
  std::uint64_t q = 0;
  if (e >= 0 || !ScaledRounded(m, e, pow10, &q)) return AppendNumber(out, v, decimals);
  char buf[48];
  char* p = buf;
  if (negative) *p++ = '-';  // also for -0 and what rounds to 0, as to_chars writes
  p = std::to_chars(p, buf + sizeof buf, q / pow10).ptr;
  if (decimals > 0) {
    *p++ = '.';
    std::uint64_t frac = q % pow10;
    for (int i = decimals - 1; i >= 0; --i) {
      p[i] = static_cast<char>('0' + frac % 10);
      frac /= 10;
    }
    p += decimals;
  }
  out->append(buf, p);
}

}  // namespace magcal::io
