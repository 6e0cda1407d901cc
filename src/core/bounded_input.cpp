#include "magcal/core/bounded_input.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

#include "magcal/core/error.h"

namespace magcal {

std::string ByteSize(std::size_t bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB"};
  int u = 0;
  while (u < 3 && bytes >= 1024 && bytes % 1024 == 0) {
    bytes /= 1024;
    ++u;
  }
  return std::to_string(bytes) + " " + units[u];
}

std::string ReadFileBounded(const std::string& path, std::size_t max_bytes,
                            const std::string& what) {
  const bool is_stdin = path == "-";
  const std::string source = is_stdin ? "<stdin>" : path;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> owned(nullptr, &std::fclose);
  std::FILE* f = stdin;
  if (!is_stdin) {
    owned.reset(std::fopen(path.c_str(), "rb"));
    if (!owned) {
      throw InputError("cannot open the " + what + ": " + std::strerror(errno), source);
    }
    f = owned.get();
  }
  std::string text;
  char buf[1 << 16];
  for (;;) {
    const std::size_t got = std::fread(buf, 1, sizeof buf, f);
    if (got == 0) break;
    if (got > max_bytes - text.size()) {
      throw InputError("the " + what + " is larger than the limit of " + ByteSize(max_bytes) +
                           " (an endless input such as /dev/zero, or not a " + what + "?)",
                       source);
    }
    text.append(buf, got);
  }
  if (std::ferror(f)) {
    throw InputError("cannot read the " + what + ": " + std::strerror(errno), source);
  }
  return text;
}

void CheckLineLengths(std::string_view text, std::size_t max_bytes, const std::string& source) {
  std::size_t start = 0, line = 1;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    if (end - start > max_bytes) {
      throw InputError("line longer than the limit of " + ByteSize(max_bytes) + ": " +
                           Excerpt(text.substr(start, end - start)),
                       source, line);
    }
    if (end == text.size()) break;
    start = end + 1;
    ++line;
  }
}

std::string Excerpt(std::string_view text, std::size_t max_bytes) {
  std::string out = "'";
  std::size_t n = text.size() < max_bytes ? text.size() : max_bytes;
  // Cut at a UTF-8 character boundary.
  while (n > 0 && n < text.size() && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    switch (c) {
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      case '\\': out += "\\\\"; break;
      case '\'': out += "\\'"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          static const char kHex[] = "0123456789abcdef";
          out += "\\x";
          out += kHex[c >> 4];
          out += kHex[c & 15];
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += "'";
  if (n < text.size()) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace magcal
