#include "csv_cells.h"

#include <fast_float/fast_float.h>

#include <charconv>
#include <cmath>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
namespace csv_detail {

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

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
        *error = "unexpected text after a closing quote (column " + std::to_string(out->size()) +
                 ")";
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

}  // namespace

// Why not SplitFields for every line: it finds each field with its own memchr call, and a
// telemetry row has tens of short fields of which a fit reads a few. One pass of 16-byte
// compares finds every boundary and the absence of quotes at once.
bool SplitUnquotedFields(std::string_view text, char delimiter, const std::vector<char>& wanted,
                         std::vector<std::string_view>* out, std::size_t* fields) {
  const std::size_t num_fields = wanted.size();
  out->resize(num_fields);
  const char* data = text.data();
  const std::size_t n = text.size();
  std::size_t field = 0;  // index of the field that starts at `start`
  std::size_t start = 0;
  auto close = [&](std::size_t end) {
    if (field >= num_fields) return false;  // more fields than the header: the slow path says so
    if (wanted[field]) (*out)[field] = std::string_view(data + start, end - start);
    ++field;
    start = end + 1;
    return true;
  };
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const ByteMasks m = Masks16(data + i, delimiter);
    if (m.quote != 0) return false;
    for (unsigned bits = m.delimiter; bits != 0; bits &= bits - 1) {
      if (!close(i + static_cast<std::size_t>(__builtin_ctz(bits)))) return false;
    }
  }
  for (; i < n; ++i) {
    if (data[i] == '"') return false;
    if (data[i] == delimiter && !close(i)) return false;
  }
  if (!close(n)) return false;
  *fields = field;
  return true;
}

std::string NumberProblem(std::string_view cell) {
  const std::string_view t = Trim(cell);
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
  const std::string_view t = Trim(cell);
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
  while (p < end && csv_detail::IsBlank(*p)) ++p;
  while (end > p && csv_detail::IsBlank(end[-1])) --end;
  if (p < end && *p == '+') ++p;
  if (p == end) return false;
  // fast_float: correctly rounded like std::from_chars, several times faster here.
  const auto r = fast_float::from_chars(p, end, *value);
  return r.ec == std::errc() && r.ptr == end && std::isfinite(*value);
}

}  // namespace magcal::io
