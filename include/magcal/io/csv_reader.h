#pragma once
// A streaming CSV reader for the files users have: a header row, columns chosen by name,
// `#` comment lines and blank lines skipped, LF or CRLF line ends, optional double-quoted fields
// ("" inside quotes is a literal quote; a quoted field may not span lines, so every line end
// ends a row). The input is read in large blocks into a fixed-size buffer, so a file of any
// length is read in constant memory; a pipe, FIFO or stdin reads like a file.
//
// Two ways to read the rows: one at a time (Next, field, Number), or all the remaining rows at
// once (ReadColumns), which splits each block into chunks of whole lines parsed in parallel and
// converts and stores only the requested columns.
//
// The SHA-256 of the bytes is computed, when asked for, on the same pass as they are read
// (CsvOptions::compute_sha256, Sha256Hex), so the input is never opened twice.
//
// Limits (CsvOptions): a line longer than max_line_bytes or a header with more than max_columns
// columns is refused with the limit named, so an input with no end (/dev/zero) cannot exhaust
// memory.
//
// Every error is an InputError naming the file, the 1-based line, and the column by name and
// number, with what was expected.

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <vector>

#include "magcal/core/progress.h"

namespace magcal::io {

class Sha256;
namespace detail {
class AsyncSha256;
}

/// Options of a CsvReader. Plain struct with documented defaults.
struct CsvOptions {
  char delimiter = ',';  ///< field separator
  char comment = '#';    ///< a line whose first non-blank character is this is skipped
  /// Read-block size, bytes: the input is read this much at a time (it grows up to
  /// max_line_bytes only if one line is longer). 4 MiB: the block read() copies is still in the
  /// last-level cache when the parse threads read it (32 MiB blocks cost 10% more CPU and 47 MB
  /// more memory on a one-day file), and ReadColumns, which reads the next block while it
  /// parses one, holds two (8 MiB blocks: the same speed, 9 MB more peak memory). A read-only
  /// mapping of the page cache was measured too and is slower still: its 4 KiB pages cost the
  /// parse 0.5 s more CPU per 0.76 GB than the copy.
  std::size_t buffer_bytes = std::size_t{4} << 20;
  /// Longest line accepted, bytes (header or row, without its line end): 16 MiB. A longer line
  /// is refused naming this limit.
  std::size_t max_line_bytes = std::size_t{16} << 20;
  /// Most columns accepted in the header: 1,048,576. More are refused naming this limit.
  std::size_t max_columns = std::size_t{1} << 20;
  /// Threads ReadColumns parses with; 0 = every hardware thread.
  int threads = 0;
  /// ReadColumns parses a block smaller than this on the calling thread only (1 MiB).
  std::size_t parallel_min_bytes = std::size_t{1} << 20;
  /// Compute the SHA-256 of the bytes as they are read (Sha256Hex). Off by default: it costs
  /// about as much CPU as parsing, and only a reader whose checksum is recorded (the data-set
  /// reader, for a calibration file's provenance) needs it.
  bool compute_sha256 = false;

  bool IsValid(std::string* why = nullptr) const;

  /// Options for a reader that looks at the header and the first rows only: a 64 KiB buffer and
  /// no checksum, so that a peek costs no more than the bytes it reads.
  static CsvOptions Peek();
};

/// A column ReadColumns converts.
struct CsvColumn {
  int column = -1;        ///< index in the header
  bool time = false;      ///< a time cell (CsvReader::TimeSeconds) instead of a number
  double scale = 1.0;     ///< each value is multiplied by this (a unit conversion)
  bool optional = false;  ///< a cell that cannot be read drops this column instead of throwing
};

namespace csv_detail {
/// Memory for CsvBlock: large sizes are mapped from the system directly, so that a block freed
/// once copied into its final array returns its memory at once (the heap would keep it).
void* AllocatePages(std::size_t bytes);
void FreePages(void* p, std::size_t bytes);
template <class T>
struct PageAllocator {
  using value_type = T;
  PageAllocator() = default;
  template <class U>
  PageAllocator(const PageAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(AllocatePages(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) { FreePages(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const PageAllocator<U>&) const {
    return true;
  }
};
}  // namespace csv_detail

/// Rows of converted columns, in the blocks they were read in (to be moved into their final
/// arrays one block at a time, so the values are never held twice).
struct CsvBlock {
  std::size_t rows = 0;
  /// rows × width, row-major, in the order of the request
  std::vector<double, csv_detail::PageAllocator<double>> values;
  /// 1-based file line of each row
  std::vector<std::size_t, csv_detail::PageAllocator<std::size_t>> lines;
  /// Bytes of input text the rows came from (with comment and blank lines among them).
  std::size_t text_bytes = 0;
};

/// Takes each block of rows ReadColumnBlocks parses, in file order.
using CsvBlockSink = std::function<void(CsvBlock&& block)>;

/// A run of whole lines of the input, unparsed (CsvReader::ReadLineBlocks), for a caller that
/// parses the rows itself, e.g. in parts on several threads (CsvRowCursor).
struct CsvLineBlock {
  /// Whole lines with their line ends (only the input's last line may lack one).
  std::string_view text;
  /// Physical lines of the input before `text` (header, comments, earlier rows): the first line
  /// of `text` is line lines_before + 1.
  std::size_t lines_before = 0;
  /// Bytes of the input up to the end of `text` (for progress).
  std::size_t end_offset = 0;
};

/// Takes each block of lines ReadLineBlocks reads, in file order.
using CsvLineSink = std::function<void(const CsvLineBlock& block)>;

/// What ReadColumns returns.
struct CsvColumns {
  std::size_t width = 0;  ///< number of requested columns
  std::size_t rows = 0;   ///< total rows over all blocks
  std::vector<CsvBlock> blocks;
  /// Per requested column: empty, or (an optional column that had an unreadable cell) the error
  /// of its first such cell; the values of a dropped column are meaningless.
  std::vector<std::string> dropped;
};

/// Thread-safety: a reader is a cursor over one input (Next() mutates it): one thread at a time
/// per object; distinct readers share nothing.
class CsvReader {
 public:
  /// Opens `path` ("-" is stdin) and reads its header row. Throws InputError if the file cannot
  /// be opened, is empty, or has no header row.
  explicit CsvReader(const std::string& path, const CsvOptions& options = {});
  /// Reads from an open stream it does not own (e.g. stdin); `source` names it in messages.
  CsvReader(std::FILE* stream, std::string source, const CsvOptions& options = {});
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  /// The file name as given ("<stdin>" for "-").
  const std::string& source() const { return source_; }
  /// Column names as written in the header (trimmed, quotes removed).
  const std::vector<std::string>& header() const { return header_; }
  std::size_t num_columns() const { return header_.size(); }
  /// The header row's text as it was in the file (without the line end).
  const std::string& header_line_text() const { return header_text_; }

  /// Index of the column whose name equals `name` ignoring case and surrounding blanks; -1 if
  /// there is none.
  int FindColumn(std::string_view name) const;
  /// As FindColumn, but throws InputError "missing column NAME; the header has: ..." if absent.
  /// `purpose` (e.g. "the field x axis") is added to the message.
  int RequireColumn(std::string_view name, std::string_view purpose = {}) const;

  /// Advances to the next data row. False at the end of the input. Throws InputError if the row
  /// has a different number of fields than the header or a quote is not closed.
  bool Next();

  /// Reads every remaining row, converting only `columns` (in parallel on CsvOptions::threads).
  /// Throws the InputError the first bad row (in file order) would give Next/Number/TimeSeconds.
  /// `progress`, if set, is called after each block with the bytes read so far (phase
  /// "reading SOURCE", total = input_size()), and once with `finished` at the end.
  CsvColumns ReadColumns(const std::vector<CsvColumn>& columns,
                         const ProgressCallback& progress = {});
  /// As ReadColumns, but hands each block to `sink` as soon as it is parsed (in file order)
  /// instead of keeping them all, so that a caller moving the values into arrays of its own
  /// holds one block at a time. The sink may move from the block it is given; a block it leaves
  /// (copied from) is reused for later rows, so that its memory is not mapped afresh. The
  /// CsvColumns returned has no blocks (rows, width, dropped as ReadColumns). An exception from
  /// `sink` ends the read and propagates.
  CsvColumns ReadColumnBlocks(const std::vector<CsvColumn>& columns, const CsvBlockSink& sink,
                              const ProgressCallback& progress = {});

  /// Hands the remaining input to `sink` in blocks of whole lines (about buffer_bytes each),
  /// unparsed and in file order, for a caller that parses the rows itself (CsvRowCursor). While
  /// the sink works on one block the next is read, on another thread into another buffer: two
  /// buffers are held, up to four while the SHA-256 (CsvOptions::compute_sha256) trails. A block's
  /// bytes are valid until the sink returns. Meanwhile the sink may use only the reader's constant
  /// parts (header, source, options, FindColumn, ColumnLabel, input_size), not Next, bytes_read or
  /// line. Afterwards Next() returns false; rows_read() and line() are not advanced (the caller's
  /// cursors count the rows). A line longer than max_line_bytes without a line end in sight is
  /// refused as by Next; an exception from `sink` ends the read and propagates.
  void ReadLineBlocks(const CsvLineSink& sink);

  /// The options the reader was opened with.
  const CsvOptions& options() const { return options_; }

  /// Lowercase hex SHA-256 of every byte of the input (CsvOptions::compute_sha256 must be on).
  /// Reads (without parsing) what has not been read yet; afterwards Next() returns false.
  std::string Sha256Hex();
  /// Bytes read from the input so far.
  std::size_t bytes_read() const { return bytes_read_; }
  /// Size of the input in bytes if it is a regular file, else 0 (a pipe, a FIFO, a terminal).
  std::size_t input_size() const { return input_size_; }

  /// 1-based line number of the current row (or of the header before the first Next()).
  std::size_t line() const { return line_; }
  /// Number of data rows read so far.
  std::size_t rows_read() const { return rows_; }
  /// The current row's text without its line end.
  std::string_view row_text() const { return row_text_; }
  /// Field `column` of the current row (unquoted, not trimmed).
  std::string_view field(int column) const { return fields_[static_cast<std::size_t>(column)]; }

  /// Field `column` parsed as a finite decimal number (fast_float; blanks around it allowed).
  /// Throws InputError naming the file, line and column for an empty cell, a malformed number,
  /// or NaN/inf.
  double Number(int column) const;
  /// Field `column` parsed as a time: a number of seconds, or an ISO 8601 UTC instant
  /// (magcal::ParseTimeSeconds). Throws InputError naming the place.
  double TimeSeconds(int column) const;

  /// "NAME (column N)" for messages.
  std::string ColumnLabel(int column) const;
  /// Throws InputError at the current line and the given column (-1: no column).
  [[noreturn]] void Fail(int column, const std::string& message) const;

 private:
  void Init();
  bool ReadLine(std::string_view* line);  // next physical line, without line end; false at EOF
  // Reads more input after begin_; false at EOF. `hash_lags`: the caller has made sure that the
  // hash no longer needs buffer_'s old content (ReadLineBlocks), so it is not waited for.
  bool Refill(bool hash_lags = false);
  void Split(std::string_view line, std::vector<std::string_view>* out);
  void CheckHeader();
  void WaitForHash();  // until every byte read is hashed
  [[noreturn]] void ThrowLineTooLong() const;

  CsvOptions options_;
  std::string source_;
  std::FILE* file_ = nullptr;
  bool owns_file_ = false;
  bool eof_ = false;
  // The read buffer, not zero-filled: its pages are touched only as input is read into them;
  // from csv_detail::AllocatePages (huge pages when large).
  struct Buffer {
    char* bytes = nullptr;
    std::size_t capacity = 0;
    Buffer() = default;
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer() {
      if (bytes) csv_detail::FreePages(bytes, capacity);
    }
    char* data() const { return bytes; }
    std::size_t size() const { return capacity; }
    void Grow(std::size_t n, std::size_t keep) {
      char* b = static_cast<char*>(csv_detail::AllocatePages(n));
      if (keep > 0) std::copy(bytes, bytes + keep, b);
      if (bytes) csv_detail::FreePages(bytes, capacity);
      bytes = b;
      capacity = n;
    }
  };
  Buffer buffer_;
  std::size_t begin_ = 0;  // first unread byte in buffer_
  std::size_t end_ = 0;    // one past the last valid byte
  std::size_t bytes_read_ = 0;
  std::size_t input_size_ = 0;
  std::size_t physical_line_ = 0;
  std::size_t line_ = 0;
  std::size_t rows_ = 0;
  std::unique_ptr<Sha256> sha_;
  // Feeds sha_ on a thread of its own; declared after buffer_ and sha_, so that it is gone
  // (having hashed what it was given) before they are.
  std::unique_ptr<detail::AsyncSha256> hasher_;
  // A thread joined when it goes out of scope (also when an exception unwinds past it).
  struct JoiningThread {
    std::thread thread;
    ~JoiningThread() {
      if (thread.joinable()) thread.join();
    }
  };
  std::string sha_hex_;
  std::string header_text_;
  std::vector<std::string> header_;
  std::unordered_map<std::string, int> index_;  // normalized name -> column
  std::vector<std::string_view> fields_;
  // Storage for quoted fields with "" escapes; a deque, so that growing it keeps the views into
  // the strings already unescaped on the line valid.
  std::deque<std::string> unescaped_;
  std::string_view row_text_;
};

/// Parses a whole cell as a finite double; false if it is not one (no exception). Accepts
/// blanks around it and a leading '+'.
bool ParseFiniteDouble(std::string_view text, double* value);

/// Lower-cased copy of `s` with surrounding blanks removed.
std::string NormalizeName(std::string_view s);

}  // namespace magcal::io
