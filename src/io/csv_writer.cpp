#include "magcal/io/csv_writer.h"

#include <charconv>
#include <cmath>

namespace magcal::io {

void AppendNumber(std::string* out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out->append("nan");
    return;
  }
  char buf[64];
  std::to_chars_result r =
      decimals < 0 ? std::to_chars(buf, buf + sizeof buf, v)
                   : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  if (r.ec != std::errc()) {  // fixed form too long for the buffer (|v| > 1e40): shortest form
    r = std::to_chars(buf, buf + sizeof buf, v);
  }
  out->append(buf, r.ptr);
}

void AppendField(std::string* out, std::string_view text, char delimiter) {
  if (text.find_first_of(std::string{delimiter, '"', '\n', '\r'}) == std::string_view::npos) {
    out->append(text);
    return;
  }
  out->push_back('"');
  for (char c : text) {
    if (c == '"') out->push_back('"');
    out->push_back(c);
  }
  out->push_back('"');
}

std::string HeaderLine(const std::vector<std::string>& names, char delimiter) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) s.push_back(delimiter);
    AppendField(&s, names[i], delimiter);
  }
  s.push_back('\n');
  return s;
}

}  // namespace magcal::io
