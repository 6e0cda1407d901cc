#include "magcal/io/csv_reader.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <span>
#include <stdexcept>

#include "async_sha256.h"
#include "csv_cells.h"
#include "magcal/core/error.h"
#include "magcal/io/flight_log.h"
#include "magcal/io/sha256.h"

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
  if (max_line_bytes < 1) return fail("max_line_bytes must be at least 1");
  if (max_columns < 1) return fail("max_columns must be at least 1");
  if (threads < 0) return fail("threads must be >= 0 (0: every hardware thread)");
  return true;
}

CsvOptions CsvOptions::Peek() {
  CsvOptions o;
  o.buffer_bytes = std::size_t{64} << 10;
  o.compute_sha256 = false;
  return o;
}

std::string NormalizeName(std::string_view s) {
  s = TrimBlanks(s);
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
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
  // A constructor that throws runs no destructor: close the file here (a refused header must not
  // leak a descriptor per call; a fuzzer or a Python loop runs out of them).
  try {
    Init();
  } catch (...) {
    hasher_.reset();
    if (owns_file_) std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

CsvReader::CsvReader(std::FILE* stream, std::string source, const CsvOptions& options)
    : options_(options), source_(std::move(source)), file_(stream), owns_file_(false) {
  Init();
}

CsvReader::~CsvReader() {
  hasher_.reset();  // hashes what it holds of buffer_ before the file goes
  if (owns_file_ && file_) std::fclose(file_);
}

void CsvReader::Init() {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("invalid CSV options: " + why, source_);
  if (options_.compute_sha256) {
    sha_ = std::make_unique<Sha256>();
    hasher_ = std::make_unique<detail::AsyncSha256>(sha_.get());
  }
  struct stat st;
  if (::fstat(::fileno(file_), &st) == 0 && S_ISREG(st.st_mode)) {
    input_size_ = static_cast<std::size_t>(st.st_size);
  }
  // A small file needs no large buffer (it grows if a line is longer).
  buffer_.Grow(input_size_ > 0 ? std::clamp<std::size_t>(input_size_ + 1, 64, options_.buffer_bytes)
                               : options_.buffer_bytes,
               0);
  std::string_view text;
  bool any_byte = false;
  while (ReadLine(&text)) {
    if (!any_byte) RefuseFlightLog(text, source_);
    any_byte = true;
    std::string_view t = TrimBlanks(text);
    if (physical_line_ == 1 && t.size() >= 3 && static_cast<unsigned char>(t[0]) == 0xEF &&
        static_cast<unsigned char>(t[1]) == 0xBB && static_cast<unsigned char>(t[2]) == 0xBF) {
      text.remove_prefix(static_cast<std::size_t>(t.data() - text.data()) + 3);  // UTF-8 BOM
      t = TrimBlanks(text);
    }
    if (t.empty() || t.front() == options_.comment) continue;
    line_ = physical_line_;
    header_text_ = std::string(text);
    Split(text, &fields_);
    header_.reserve(fields_.size());
    for (std::string_view f : fields_) header_.emplace_back(TrimBlanks(f));
    CheckHeader();
    fields_.clear();
    return;
  }
  throw InputError(any_byte ? "no header row: the file holds only comments and blank lines"
                            : "the file is empty: expected a header row of column names",
                   source_);
}

void CsvReader::CheckHeader() {
  index_.reserve(header_.size());
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i].empty()) {
      throw InputError("empty column name in the header (column " + std::to_string(i + 1) + ")",
                       source_, line_);
    }
    const auto [it, inserted] = index_.emplace(NormalizeName(header_[i]), static_cast<int>(i));
    if (!inserted) {
      throw InputError("duplicate column name " + csv_detail::Quoted(header_[i]) + " (columns " +
                           std::to_string(it->second + 1) + " and " + std::to_string(i + 1) + ")",
                       source_, line_);
    }
  }
}

void CsvReader::WaitForHash() {
  if (hasher_) hasher_->WaitAll();
}

bool CsvReader::Refill(bool hash_lags) {
  // Large reads are hashed on the hasher's thread while they are parsed: it may still be
  // reading the bytes a memmove or read would overwrite, unless the caller has seen to that.
  if (!hash_lags) WaitForHash();
  if (eof_) return false;
  // Move the unread bytes to the front, grow if they fill the buffer, and read more.
  const std::size_t partial = end_ - begin_;
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, partial);
    begin_ = 0;
    end_ = partial;
  }
  if (end_ == buffer_.size()) buffer_.Grow(buffer_.size() * 2, end_);
  const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
  if (got == 0) {
    if (std::ferror(file_)) {
      throw InputError(std::string("read error: ") + std::strerror(errno), source_,
                       physical_line_ + 1);
    }
    eof_ = true;
    return false;
  }
  const char* fresh = buffer_.data() + end_;
  end_ += got;
  bytes_read_ += got;
  if (hasher_) hasher_->Add({fresh, got});
  return true;
}

void CsvReader::ThrowLineTooLong() const {
  throw InputError("line longer than " + std::to_string(options_.max_line_bytes) +
                       " bytes (the limit, CsvOptions::max_line_bytes): not a CSV file of rows, "
                       "or one without line ends",
                   source_, physical_line_ + 1);
}

bool CsvReader::ReadLine(std::string_view* line) {
  for (;;) {
    const char* start = buffer_.data() + begin_;
    const void* nl = std::memchr(start, '\n', end_ - begin_);
    if (nl || (eof_ && begin_ < end_)) {
      const char* stop = nl ? static_cast<const char*>(nl) : buffer_.data() + end_;
      std::size_t len = static_cast<std::size_t>(stop - start);
      begin_ += nl ? len + 1 : len;
      if (len > 0 && start[len - 1] == '\r') --len;
      if (len > options_.max_line_bytes) ThrowLineTooLong();
      *line = std::string_view(start, len);
      ++physical_line_;
      return true;
    }
    if (eof_) return false;
    if (end_ - begin_ > options_.max_line_bytes + 1) ThrowLineTooLong();
    Refill();
  }
}

void CsvReader::Split(std::string_view text, std::vector<std::string_view>* out) {
  std::string error;
  if (!csv_detail::SplitFields(text, options_.delimiter, options_.max_columns, out, &unescaped_,
                               &error)) {
    line_ = physical_line_;
    throw InputError(error, source_, line_);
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

std::string CsvReader::Sha256Hex() {
  if (!sha_) throw std::logic_error("CsvReader::Sha256Hex: CsvOptions::compute_sha256 is off");
  if (sha_hex_.empty()) {
    begin_ = end_;  // what is left is hashed, not parsed
    while (Refill()) begin_ = end_;
    WaitForHash();
    sha_hex_ = sha_->FinalHex();
    fields_.clear();
    row_text_ = {};
  }
  return sha_hex_;
}

int CsvReader::FindColumn(std::string_view name) const {
  const auto it = index_.find(NormalizeName(name));
  return it == index_.end() ? -1 : it->second;
}

int CsvReader::RequireColumn(std::string_view name, std::string_view purpose) const {
  const int c = FindColumn(name);
  if (c >= 0) return c;
  std::string list;
  for (const auto& h : header_) {
    if (list.size() > 2000) {
      list += ",... (" + std::to_string(header_.size()) + " columns)";
      break;
    }
    list += (list.empty() ? "" : ",") + h;
  }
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
  Fail(column, csv_detail::NumberProblem(cell));
}

double CsvReader::TimeSeconds(int column) const {
  double v = 0.0;
  std::string error;
  if (csv_detail::ParseTimeCell(field(column), source_, &v, &error)) return v;
  Fail(column, error);
}

}  // namespace magcal::io
