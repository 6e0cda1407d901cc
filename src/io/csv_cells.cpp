#include "csv_cells.h"

#include <fast_float/fast_float.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
namespace csv_detail {

std::string Quoted(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string t(s.substr(0, kMax));
  for (char& c : t) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  if (s.size() > kMax) t += "...";
  return "'" + t + "'";
}

bool SplitFields(std::string_view text, char d, std::size_t max_fields,
                 std::vector<std::string_view>* out, std::deque<std::string>* unescaped,
                 std::string* error) {
  out->clear();
  std::size_t quoted = 0;
  std::size_t pos = 0;
  const std::size_t n = text.size();
  for (;;) {
    if (out->size() >= max_fields) {
      *error = "more than " + std::to_string(max_fields) +
               " fields on one line (the limit, CsvOptions::max_columns)";
      return false;
    }
    // Skip blanks before a possible opening quote.
    std::size_t q = pos;
    while (q < n && IsBlank(text[q])) ++q;
    if (q < n && text[q] == '"') {
      std::size_t i = q + 1;
      bool escaped = false;
      for (;;) {
        if (i >= n) {
          *error = "unterminated quoted field (column " + std::to_string(out->size() + 1) +
                   "; a quoted field may not span lines)";
          return false;
        }
        if (text[i] == '"') {
          if (i + 1 < n && text[i + 1] == '"') {
            escaped = true;
            i += 2;
            continue;
          }
          break;
        }
        ++i;
      }
      std::string_view inner = text.substr(q + 1, i - q - 1);
      if (escaped) {
        if (unescaped->size() <= quoted) unescaped->resize(quoted + 1);
        std::string& s = (*unescaped)[quoted++];
        s.clear();
        for (std::size_t k = 0; k < inner.size(); ++k) {
          s.push_back(inner[k]);
          if (inner[k] == '"') ++k;
        }
        inner = s;
      }
      out->push_back(inner);
      std::size_t j = i + 1;
      while (j < n && IsBlank(text[j])) ++j;
      if (j == n) return true;
      if (text[j] != d) {
        *error =
            "unexpected text after a closing quote (column " + std::to_string(out->size()) + ")";
        return false;
      }
      pos = j + 1;
      continue;
    }
    const void* hit = std::memchr(text.data() + pos, d, n - pos);
    if (!hit) {
      out->push_back(text.substr(pos));
      return true;
    }
    const std::size_t at = static_cast<std::size_t>(static_cast<const char*>(hit) - text.data());
    out->push_back(text.substr(pos, at - pos));
    pos = at + 1;
  }
}

namespace {

// Bit i set where byte i of the 16 at `p` equals the delimiter or a double quote (SSE2), or
// computed byte by byte elsewhere.
struct ByteMasks {
  unsigned delimiter = 0;
  unsigned quote = 0;
};

inline ByteMasks Masks16(const char* p, char delimiter) {
  ByteMasks m;
#if defined(__SSE2__)
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p));
  m.delimiter =
      static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_set1_epi8(delimiter))));
  m.quote = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_set1_epi8('"'))));
#else
  for (unsigned i = 0; i < 16; ++i) {
    m.delimiter |= static_cast<unsigned>(p[i] == delimiter) << i;
    m.quote |= static_cast<unsigned>(p[i] == '"') << i;
  }
#endif
  return m;
}

// The delimiters in [p, p + n); false if a double quote is among the bytes. SSE2: each 16-byte
// compare is subtracted from byte counters (a match is -1), summed every 255 steps before one
// could wrap: no branch per 16 bytes but the loop's.
bool CountDelimiters(const char* p, std::size_t n, char delimiter, std::size_t* count) {
  std::size_t total = 0;
  std::size_t i = 0;
#if defined(__SSE2__)
  const __m128i delim = _mm_set1_epi8(delimiter);
  const __m128i quote = _mm_set1_epi8('"');
  const __m128i zero = _mm_setzero_si128();
  __m128i any_quote = zero;
  while (i + 16 <= n) {
    __m128i counts = zero;
    const std::size_t steps = std::min<std::size_t>((n - i) / 16, 255);
    for (std::size_t s = 0; s < steps; ++s, i += 16) {
      const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i));
      counts = _mm_sub_epi8(counts, _mm_cmpeq_epi8(v, delim));
      any_quote = _mm_or_si128(any_quote, _mm_cmpeq_epi8(v, quote));
    }
    std::uint64_t sums[2];  // the byte counters summed in two 64-bit lanes
    _mm_storeu_si128(reinterpret_cast<__m128i*>(sums), _mm_sad_epu8(counts, zero));
    total += static_cast<std::size_t>(sums[0] + sums[1]);
  }
  if (_mm_movemask_epi8(any_quote) != 0) return false;
#endif
  for (; i < n; ++i) {
    if (p[i] == '"') return false;
    total += p[i] == delimiter ? 1 : 0;
  }
  *count = total;
  return true;
}

}  // namespace

// Number of physical lines in [p, end): its line ends, and one more for a last line without one.
std::size_t CountLines(const char* p, const char* end) {
  if (p == end) return 0;
  std::size_t n = end[-1] == '\n' ? 0 : 1;
  const char* q = p;
#if defined(__SSE2__)
  // Each match subtracts -1 from its byte of `acc`: at most 255 rounds before the bytes are
  // summed (no popcount instruction in the baseline x86-64 ISA).
  const __m128i nl = _mm_set1_epi8('\n');
  const __m128i zero = _mm_setzero_si128();
  while (q + 16 <= end) {
    __m128i acc = zero;
    for (int k = 0; k < 255 && q + 16 <= end; ++k, q += 16) {
      acc = _mm_sub_epi8(acc,
                         _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(q)), nl));
    }
    const __m128i sums = _mm_sad_epu8(acc, zero);  // two 64-bit lanes
    n += static_cast<std::size_t>(_mm_cvtsi128_si32(sums)) +
         static_cast<std::size_t>(_mm_extract_epi16(sums, 4));
  }
#endif
  for (; q < end; ++q) n += *q == '\n';
  return n;
}

std::size_t SplitCount(const std::vector<char>& wanted) {
  std::size_t split = wanted.size();
  while (split > 0 && !wanted[split - 1]) --split;
  return split;
}

// Why not SplitFields for every line: it finds each field with its own memchr call, and a
// telemetry row has tens of short fields of which a fit reads a few. One pass of 16-byte
// compares finds every boundary and the absence of quotes at once; past the last wanted field
// a count of the delimiters is all the row length check needs (a simulated pass
// row has 24 fields of which a fit reads the first 10: the rest is two thirds of its bytes).
bool SplitUnquotedFields(std::string_view text, char delimiter, const std::vector<char>& wanted,
                         std::size_t split, std::vector<std::string_view>* out,
                         std::size_t* fields) {
  const std::size_t num_fields = wanted.size();
  out->resize(num_fields);
  const char* data = text.data();
  const std::size_t n = text.size();
  std::size_t field = 0;  // index of the field that starts at `start`
  std::size_t start = 0;
  auto close = [&](std::size_t end) {
    if (wanted[field]) (*out)[field] = std::string_view(data + start, end - start);
    ++field;
    start = end + 1;
  };
  std::size_t i = 0;
  for (; i + 16 <= n && field < split; i += 16) {
    const ByteMasks m = Masks16(data + i, delimiter);
    if (m.quote != 0) return false;
    unsigned bits = m.delimiter;
    for (; bits != 0 && field < split; bits &= bits - 1) {
      close(i + static_cast<std::size_t>(__builtin_ctz(bits)));
    }
    for (; bits != 0; bits &= bits - 1) ++field;  // past `split` in these 16 bytes
  }
  for (; i < n && field < split; ++i) {
    if (data[i] == '"') return false;
    if (data[i] == delimiter) close(i);
  }
  if (field < split) {
    close(n);  // the line ends within the wanted fields
  } else {
    std::size_t rest = 0;  // past `split`: the delimiters only counted
    if (!CountDelimiters(data + i, n - i, delimiter, &rest)) return false;
    field += rest + 1;
  }
  if (field > num_fields) return false;  // more fields than the header: the slow path says so
  *fields = field;
  return true;
}

std::string NumberProblem(std::string_view cell) {
  const std::string_view t = TrimBlanks(cell);
  if (t.empty()) return "empty cell: expected a number";
  std::string_view u = t;
  if (!u.empty() && (u.front() == '+' || u.front() == '-')) u.remove_prefix(1);
  const std::string lower = NormalizeName(u.substr(0, 3));
  if (lower == "nan" || lower == "inf") {
    return "value " + Quoted(t) + " is not finite (NaN or infinity): expected a finite number";
  }
  // The text is a number whose value is out of range, or it is malformed.
  double tmp = 0.0;
  std::string_view s = t;
  if (s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, tmp);
  if (ec == std::errc::result_out_of_range && ptr == end) {
    return "value " + Quoted(t) + " is out of the range of a double";
  }
  return "malformed number " + Quoted(t) + ": expected a decimal number such as -1234.5";
}

bool ParseTimeCell(std::string_view cell, const std::string& source, double* value,
                   std::string* error) {
  if (ParseFiniteDouble(cell, value)) return true;
  const std::string_view t = TrimBlanks(cell);
  if (t.empty()) {
    *error = "empty cell: expected a time (seconds or ISO 8601 UTC)";
    return false;
  }
  try {
    *value = ParseTimeSeconds(t, source);
    return true;
  } catch (const InputError& e) {
    *error = "malformed time " + Quoted(t) +
             ": expected seconds or an ISO 8601 UTC instant such as 2010-12-01T00:00:00Z (" +
             e.message() + ")";
    return false;
  }
}

}  // namespace csv_detail

bool ParseFiniteDouble(std::string_view text, double* value) {
  const char* p = text.data();
  const char* end = p + text.size();
  while (p < end && IsBlank(*p)) ++p;
  while (end > p && IsBlank(end[-1])) --end;
  if (p < end && *p == '+') {
    ++p;
    if (p < end && (*p == '-' || *p == '+')) return false;  // "+-9728": one sign only
  }
  if (p == end) return false;
  // fast_float: correctly rounded like std::from_chars, several times faster here.
  const auto r = fast_float::from_chars(p, end, *value);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(*value);
}

}  // namespace magcal::io
