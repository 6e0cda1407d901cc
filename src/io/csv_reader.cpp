#include "magcal/io/csv_reader.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <span>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/flight_log.h"

namespace magcal::io {
namespace {

/// A flight log given where CSV is read: say what it is and how to read it, not "row has 1 field".
void RefuseFlightLog(std::string_view first_line, const std::string& source) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(first_line.data());
  const LogFormat format = DetectLogFormat(std::span<const std::uint8_t>(p, first_line.size()));
  if (format == LogFormat::kUnknown) return;
  throw InputError(std::string("this is a ") +
                       (format == LogFormat::kULog ? "PX4 " : "ArduPilot ") +
                       LogFormatName(format) +
                       " flight log, not CSV: `magcal log FILE` lists what it holds and "
                       "`magcal log FILE --csv TOPIC` writes a topic as CSV",
                   source);
}

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsBlank(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlank(s.back())) s.remove_suffix(1);
  return s;
}

std::string Quoted(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string t(s.substr(0, kMax));
  if (s.size() > kMax) t += "...";
  return "'" + t + "'";
}

}  // namespace

bool CsvOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* m) {
    if (why) *why = m;
    return false;
  };
  if (delimiter == '"' || delimiter == '\n' || delimiter == '\r') {
    return fail("delimiter must not be a quote or a line end");
  }
  if (comment == delimiter) return fail("comment character must differ from the delimiter");
  if (buffer_bytes < 64) return fail("buffer_bytes must be at least 64");
  return true;
}

std::string NormalizeName(std::string_view s) {
  s = Trim(s);
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

bool ParseFiniteDouble(std::string_view text, double* value) {
  text = Trim(text);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

CsvReader::CsvReader(const std::string& path, const CsvOptions& options) : options_(options) {
  if (path == "-") {
    source_ = "<stdin>";
    file_ = stdin;
    owns_file_ = false;
  } else {
    source_ = path;
    file_ = std::fopen(path.c_str(), "rb");
    if (!file_) throw InputError(std::string("cannot open: ") + std::strerror(errno), path);
    owns_file_ = true;
  }
  Init();
}

CsvReader::CsvReader(std::FILE* stream, std::string source, const CsvOptions& options)
    : options_(options), source_(std::move(source)), file_(stream), owns_file_(false) {
  Init();
}

CsvReader::~CsvReader() {
  if (owns_file_ && file_) std::fclose(file_);
}

void CsvReader::Init() {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("invalid CSV options: " + why, source_);
  buffer_.resize(options_.buffer_bytes);
  std::string_view text;
  bool any_byte = false;
  while (ReadLine(&text)) {
    if (!any_byte) RefuseFlightLog(text, source_);
    any_byte = true;
    std::string_view t = Trim(text);
    if (physical_line_ == 1 && t.size() >= 3 && static_cast<unsigned char>(t[0]) == 0xEF &&
        static_cast<unsigned char>(t[1]) == 0xBB && static_cast<unsigned char>(t[2]) == 0xBF) {
      text.remove_prefix(static_cast<std::size_t>(t.data() - text.data()) + 3);  // UTF-8 BOM
      t = Trim(text);
    }
    if (t.empty() || t.front() == options_.comment) continue;
    line_ = physical_line_;
    header_text_ = std::string(text);
    Split(text, &fields_);
    header_.reserve(fields_.size());
    for (std::string_view f : fields_) header_.emplace_back(Trim(f));
    for (std::size_t i = 0; i < header_.size(); ++i) {
      if (header_[i].empty()) {
        throw InputError("empty column name in the header (column " + std::to_string(i + 1) + ")",
                         source_, line_);
      }
      for (std::size_t j = 0; j < i; ++j) {
        if (NormalizeName(header_[i]) == NormalizeName(header_[j])) {
          throw InputError("duplicate column name '" + header_[i] + "' (columns " +
                               std::to_string(j + 1) + " and " + std::to_string(i + 1) + ")",
                           source_, line_);
        }
      }
    }
    fields_.clear();
    return;
  }
  throw InputError(any_byte ? "no header row: the file holds only comments and blank lines"
                            : "the file is empty: expected a header row of column names",
                   source_);
}

bool CsvReader::ReadLine(std::string_view* line) {
  for (;;) {
    const char* start = buffer_.data() + begin_;
    const void* nl = std::memchr(start, '\n', end_ - begin_);
    if (nl) {
      const char* stop = static_cast<const char*>(nl);
      std::size_t len = static_cast<std::size_t>(stop - start);
      begin_ += len + 1;
      if (len > 0 && start[len - 1] == '\r') --len;
      *line = std::string_view(start, len);
      ++physical_line_;
      return true;
    }
    if (eof_) {
      if (begin_ == end_) return false;
      std::size_t len = end_ - begin_;  // last line without a line end
      begin_ = end_;
      if (len > 0 && start[len - 1] == '\r') --len;
      *line = std::string_view(start, len);
      ++physical_line_;
      return true;
    }
    // Move the partial line to the front, grow if it fills the buffer, and read more.
    const std::size_t partial = end_ - begin_;
    if (begin_ > 0) {
      std::memmove(buffer_.data(), buffer_.data() + begin_, partial);
      begin_ = 0;
      end_ = partial;
    }
    if (end_ == buffer_.size()) buffer_.resize(buffer_.size() * 2);
    const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
    end_ += got;
    if (got == 0) {
      if (std::ferror(file_)) {
        throw InputError(std::string("read error: ") + std::strerror(errno), source_,
                         physical_line_ + 1);
      }
      eof_ = true;
    }
  }
}

void CsvReader::Split(std::string_view text, std::vector<std::string_view>* out) {
  out->clear();
  const char d = options_.delimiter;
  std::size_t quoted = 0;
  std::size_t pos = 0;
  const std::size_t n = text.size();
  for (;;) {
    // Skip blanks before a possible opening quote.
    std::size_t q = pos;
    while (q < n && IsBlank(text[q])) ++q;
    if (q < n && text[q] == '"') {
      std::size_t i = q + 1;
      bool escaped = false;
      for (;;) {
        if (i >= n) {
          line_ = physical_line_;
          throw InputError(
              "unterminated quoted field (column " + std::to_string(out->size() + 1) + ")", source_,
              line_);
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
        if (unescaped_.size() <= quoted) unescaped_.resize(quoted + 1);
        std::string& s = unescaped_[quoted++];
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
      if (j == n) return;
      if (text[j] != d) {
        line_ = physical_line_;
        throw InputError(
            "unexpected text after a closing quote (column " + std::to_string(out->size()) + ")",
            source_, line_);
      }
      pos = j + 1;
      continue;
    }
    const void* hit = std::memchr(text.data() + pos, d, n - pos);
    if (!hit) {
      out->push_back(text.substr(pos));
      return;
    }
    const std::size_t at = static_cast<std::size_t>(static_cast<const char*>(hit) - text.data());
    out->push_back(text.substr(pos, at - pos));
    pos = at + 1;
  }
}

bool CsvReader::Next() {
  std::string_view text;
  while (ReadLine(&text)) {
    // Fast path: a data line starts with a digit, sign or quote; otherwise check for blank/comment.
    std::size_t i = 0;
    while (i < text.size() && IsBlank(text[i])) ++i;
    if (i == text.size() || text[i] == options_.comment) continue;
    line_ = physical_line_;
    row_text_ = text;
    Split(text, &fields_);
    if (fields_.size() != header_.size()) {
      throw InputError("row has " + std::to_string(fields_.size()) + " fields, the header has " +
                           std::to_string(header_.size()) + " (unequal row length)",
                       source_, line_);
    }
    ++rows_;
    return true;
  }
  fields_.clear();
  row_text_ = {};
  return false;
}

int CsvReader::FindColumn(std::string_view name) const {
  const std::string want = NormalizeName(name);
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (NormalizeName(header_[i]) == want) return static_cast<int>(i);
  }
  return -1;
}

int CsvReader::RequireColumn(std::string_view name, std::string_view purpose) const {
  const int c = FindColumn(name);
  if (c >= 0) return c;
  std::string list;
  for (const auto& h : header_) list += (list.empty() ? "" : ",") + h;
  std::string msg = "missing column '" + std::string(name) + "'";
  if (!purpose.empty()) msg += " (" + std::string(purpose) + ")";
  msg += "; the header has: " + list;
  throw InputError(msg, source_, 0, std::string(name));
}

std::string CsvReader::ColumnLabel(int column) const {
  if (column < 0 || static_cast<std::size_t>(column) >= header_.size()) return {};
  return header_[static_cast<std::size_t>(column)] + " (column " + std::to_string(column + 1) + ")";
}

void CsvReader::Fail(int column, const std::string& message) const {
  throw InputError(message, source_, line_, ColumnLabel(column));
}

double CsvReader::Number(int column) const {
  const std::string_view cell = field(column);
  double v = 0.0;
  if (ParseFiniteDouble(cell, &v)) return v;
  const std::string_view t = Trim(cell);
  if (t.empty()) Fail(column, "empty cell: expected a number");
  std::string_view u = t;
  if (!u.empty() && (u.front() == '+' || u.front() == '-')) u.remove_prefix(1);
  const std::string lower = NormalizeName(u);
  if (lower.rfind("nan", 0) == 0 || lower.rfind("inf", 0) == 0) {
    Fail(column,
         "value " + Quoted(t) + " is not finite (NaN or infinity): expected a finite number");
  }
  // from_chars succeeded on the text but the value is out of range, or the text is malformed.
  double tmp = 0.0;
  const char* end = t.data() + t.size();
  std::string_view s = t;
  if (s.front() == '+') s.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(s.data(), end, tmp);
  if (ec == std::errc::result_out_of_range) {
    Fail(column, "value " + Quoted(t) + " is out of the range of a double");
  }
  (void)ptr;
  Fail(column, "malformed number " + Quoted(t) + ": expected a decimal number such as -1234.5");
}

double CsvReader::TimeSeconds(int column) const {
  const std::string_view cell = field(column);
  double v = 0.0;
  if (ParseFiniteDouble(cell, &v)) return v;
  const std::string_view t = Trim(cell);
  if (t.empty()) Fail(column, "empty cell: expected a time (seconds or ISO 8601 UTC)");
  try {
    return ParseTimeSeconds(t, source_);
  } catch (const InputError& e) {
    Fail(column,
         "malformed time " + Quoted(t) +
             ": expected seconds or an ISO 8601 UTC instant such as 2010-12-01T00:00:00Z (" +
             e.message() + ")");
  }
}

}  // namespace magcal::io
