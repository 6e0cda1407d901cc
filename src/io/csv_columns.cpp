// CsvReader::ReadColumns: every remaining row, only the requested columns converted, each block
// of input split into chunks of whole lines parsed on several threads. A quoted field never
// spans lines, so every line end ends a row and a chunk boundary at a line end is always a row
// boundary; quotes, comments and blank lines are handled inside each chunk as by Next().
#include <sys/mman.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <limits>
#include <new>
#include <stdexcept>
#include <thread>

#include "csv_cells.h"
#include "magcal/core/error.h"
#include "magcal/core/huge_pages.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {

namespace csv_detail {

namespace {
constexpr std::size_t kMapBytes = std::size_t{64} << 10;
constexpr std::size_t kHugePage = kHugePageBytes;

// Whole 4 KiB pages, or from 1 MiB on whole huge pages: a block of 1 MiB or more costs up to
// 2 MiB more memory than it asks for, but no 4 KiB page at all.
std::size_t MappedBytes(std::size_t bytes) {
  if (bytes >= kHugePage / 2) return (bytes + kHugePage - 1) / kHugePage * kHugePage;
  return (bytes + 4095) / 4096 * 4096;
}
}  // namespace

// Why not malloc: on a virtual machine a page fault costs microseconds, and a 10^7-row read
// touches gigabytes of fresh pages. A block of 1 MiB or more is mapped 2 MiB-aligned in whole
// huge pages and advised for transparent huge pages (one fault per 2 MiB where the kernel
// allows it, i.e. THP "madvise" or "always"); a smaller mapped block is populated at once
// (MAP_POPULATE: its pages are zero-filled by the kernel in one call instead of one trap each).
// Both come back to the system at once when freed. Measured on this project's 2-core VM
// (build/bench/first_touch), the first writes to a fresh 1.45 MB block: 5–8 ms from malloc,
// 2.2 ms populated, 0.2 ms on a huge page.
void* AllocatePages(std::size_t bytes) {
  if (bytes < kMapBytes) {
    if (void* p = std::malloc(bytes > 0 ? bytes : 1)) return p;
    throw std::bad_alloc();
  }
  const std::size_t size = MappedBytes(bytes);
  if (size < kHugePage) {
    void* p = ::mmap(nullptr, size, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return p;
  }
  // Over-map by one huge page and trim both ends to an aligned range.
  void* raw =
      ::mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const auto base = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (base + kHugePage - 1) & ~(std::uintptr_t{kHugePage} - 1);
  if (aligned > base) ::munmap(raw, aligned - base);
  const std::size_t tail = (base + size + kHugePage) - (aligned + size);
  if (tail > 0) ::munmap(reinterpret_cast<void*>(aligned + size), tail);
  void* p = reinterpret_cast<void*>(aligned);
  AdviseHugePages(p, size);  // advice only: without THP the pages are 4 KiB
  return p;
}

void FreePages(void* p, std::size_t bytes) {
  if (bytes < kMapBytes) {
    std::free(p);
  } else {
    ::munmap(p, MappedBytes(bytes));
  }
}

}  // namespace csv_detail

namespace {

constexpr std::size_t kNoLine = std::numeric_limits<std::size_t>::max();

struct ChunkError {
  std::size_t line = kNoLine;  // chunk-relative, 1-based; kNoLine: none
  int column = -1;
  std::string message;
};

// What one chunk of lines gave.
struct ChunkResult {
  CsvBlock block;  // lines chunk-relative until the chunk is placed in the file
  std::size_t physical_lines = 0;
  ChunkError error;                 // the first bad row (parsing stops there)
  std::vector<ChunkError> dropped;  // per requested column: its first unreadable optional cell
};

struct ChunkJob {
  const char* begin;
  const char* end;
  const std::vector<CsvColumn>* columns;
  std::size_t num_fields;  // the header's
  const CsvOptions* options;
  const std::string* source;
};

void ParseChunk(const ChunkJob& job, ChunkResult* res) {
  const std::vector<CsvColumn>& cols = *job.columns;
  const std::size_t width = cols.size();
  res->dropped.assign(width, ChunkError{});
  res->block.values.clear();  // a block handed back by the sink: its memory is reused
  res->block.lines.clear();
  const std::size_t upper = csv_detail::CountLines(job.begin, job.end);
  res->block.values.reserve(upper * width);
  res->block.lines.reserve(upper);
  std::vector<std::string_view> fields;
  std::deque<std::string> unescaped;
  std::vector<bool> alive(width, true);
  std::vector<char> wanted(job.num_fields, 0);  // the fields a request reads
  for (const CsvColumn& c : cols) wanted[static_cast<std::size_t>(c.column)] = 1;
  const std::size_t split = csv_detail::SplitCount(wanted);
  std::string error;
  const char* p = job.begin;
  std::size_t line = 0;
  while (p < job.end) {
    const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(job.end - p));
    const char* stop = nl ? static_cast<const char*>(nl) : job.end;
    std::string_view text(p, static_cast<std::size_t>(stop - p));
    p = nl ? stop + 1 : job.end;
    ++line;
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    if (text.size() > job.options->max_line_bytes) {
      res->error = {line, -1,
                    "line longer than " + std::to_string(job.options->max_line_bytes) +
                        " bytes (the limit, CsvOptions::max_line_bytes)"};
      break;
    }
    std::size_t i = 0;
    while (i < text.size() && IsBlank(text[i])) ++i;
    if (i == text.size() || text[i] == job.options->comment) continue;
    std::size_t num_fields = 0;
    if (!csv_detail::SplitUnquotedFields(text, job.options->delimiter, wanted, split, &fields,
                                         &num_fields)) {
      if (!csv_detail::SplitFields(text, job.options->delimiter, job.options->max_columns, &fields,
                                   &unescaped, &error)) {
        res->error = {line, -1, error};
        break;
      }
      num_fields = fields.size();
    }
    if (num_fields != job.num_fields) {
      res->error = {line, -1,
                    "row has " + std::to_string(num_fields) + " fields, the header has " +
                        std::to_string(job.num_fields) + " (unequal row length)"};
      break;
    }
    bool bad = false;
    for (std::size_t k = 0; k < width && !bad; ++k) {
      const CsvColumn& c = cols[k];
      const std::string_view cell = fields[static_cast<std::size_t>(c.column)];
      double v = 0.0;
      bool ok = true;
      if (!alive[k]) {
        v = 0.0;
      } else if (c.time) {
        ok = csv_detail::ParseTimeCell(cell, *job.source, &v, &error);
      } else {
        ok = ParseFiniteDouble(cell, &v);
        if (!ok) error = csv_detail::NumberProblem(cell);
      }
      if (!ok) {
        if (c.optional) {
          res->dropped[k] = {line, c.column, error};
          alive[k] = false;
          v = 0.0;
        } else {
          res->error = {line, c.column, error};
          bad = true;
        }
      }
      res->block.values.push_back(v * c.scale);
    }
    if (bad) {
      res->block.values.resize(res->block.lines.size() * width);
      break;
    }
    res->block.lines.push_back(line);
  }
  res->block.rows = res->block.lines.size();
  res->block.text_bytes = static_cast<std::size_t>(job.end - job.begin);
  res->physical_lines = line;
}

// Chunk boundaries: `n` pieces of [begin, end) cut just after a line end.
std::vector<const char*> Cut(const char* begin, const char* end, std::size_t n) {
  std::vector<const char*> cuts{begin};
  const std::size_t size = static_cast<std::size_t>(end - begin);
  for (std::size_t i = 1; i < n; ++i) {
    const char* target = begin + size * i / n;
    if (target <= cuts.back()) continue;
    const void* nl = std::memchr(target, '\n', static_cast<std::size_t>(end - target));
    if (!nl) break;
    const char* cut = static_cast<const char*>(nl) + 1;
    if (cut >= end) break;
    cuts.push_back(cut);
  }
  cuts.push_back(end);
  return cuts;
}

}  // namespace

CsvColumns CsvReader::ReadColumns(const std::vector<CsvColumn>& columns,
                                  const ProgressCallback& progress) {
  std::vector<CsvBlock> blocks;
  CsvColumns out = ReadColumnBlocks(
      columns, [&blocks](CsvBlock&& b) { blocks.push_back(std::move(b)); }, progress);
  out.blocks = std::move(blocks);
  return out;
}

// The input comes in blocks of whole lines from ReadLineBlocks, which reads (and hashes) the
// next block on other threads while this one is parsed: reading, hashing and parsing overlap,
// so that a 2-core machine is busy on both cores (a parse that waited for each read left
// about a third of the second core idle).
CsvColumns CsvReader::ReadColumnBlocks(const std::vector<CsvColumn>& columns,
                                       const CsvBlockSink& sink, const ProgressCallback& progress) {
  Progress report;
  report.phase = "reading " + source_;
  report.total = input_size_;
  for (const CsvColumn& c : columns) {
    if (c.column < 0 || static_cast<std::size_t>(c.column) >= header_.size()) {
      throw std::logic_error("CsvReader::ReadColumns: column index out of range");
    }
  }
  CsvColumns out;
  out.width = columns.size();
  out.dropped.assign(columns.size(), std::string());
  const std::size_t threads = options_.threads > 0
                                  ? static_cast<std::size_t>(options_.threads)
                                  : std::max(1u, std::thread::hardware_concurrency());
  // A block of lines parsed, waiting for the sink: its chunks' results (whose blocks, once the
  // sink has left them, are reused: their pages are mapped already, no fresh zeroed memory),
  // where its lines start and the input offset at its end.
  struct Parsed {
    std::vector<ChunkResult> results;
    std::size_t lines_before = 0, end_offset = 0;
  };
  Parsed pending, parsing;
  bool have_pending = false;
  std::size_t rows = 0, last_row_line = line_;
  // The results of one block to the sink in file order; the first bad row throws.
  auto deliver = [&](Parsed& p) {
    std::size_t physical = p.lines_before;
    for (ChunkResult& r : p.results) {
      const std::size_t base = physical;
      for (std::size_t k = 0; k < columns.size(); ++k) {
        const ChunkError& d = r.dropped[k];
        if (d.line != kNoLine && out.dropped[k].empty()) {
          out.dropped[k] =
              InputError(d.message, source_, base + d.line, ColumnLabel(d.column)).what();
        }
      }
      if (r.error.line != kNoLine) {
        line_ = base + r.error.line;
        throw InputError(r.error.message, source_, line_, ColumnLabel(r.error.column));
      }
      physical += r.physical_lines;
      if (r.block.rows == 0) continue;
      for (std::size_t& l : r.block.lines) l += base;
      last_row_line = r.block.lines.back();
      rows += r.block.rows;
      sink(std::move(r.block));  // what the sink leaves stays in `r` for reuse
    }
    report.done = p.end_offset;
    if (progress) progress(report);
  };
  // While the chunks of one block are parsed on `threads` threads, the calling thread hands the
  // previous block to the sink (and ReadLineBlocks reads the next): the sink's copying into its
  // arrays overlaps the parse instead of leaving the other threads idle.
  ReadLineBlocks([&](const CsvLineBlock& lines) {
    const char* start = lines.text.data();
    const char* stop = start + lines.text.size();
    const std::vector<const char*> cuts =
        Cut(start, stop, lines.text.size() < options_.parallel_min_bytes ? 1 : threads);
    const std::size_t n = cuts.size() - 1;
    parsing.results.resize(n);
    parsing.lines_before = lines.lines_before;
    parsing.end_offset = lines.end_offset;
    auto job = [&](std::size_t i) {
      return ChunkJob{cuts[i], cuts[i + 1], &columns, header_.size(), &options_, &source_};
    };
    {
      const std::size_t first_worker = have_pending ? 0 : 1;  // else chunk 0 is parsed here
      std::vector<JoiningThread> pool(n - first_worker);      // joined also if the sink throws
      for (std::size_t i = first_worker; i < n; ++i) {
        pool[i - first_worker].thread =
            std::thread([&, i] { ParseChunk(job(i), &parsing.results[i]); });
      }
      if (have_pending) {
        deliver(pending);
      } else {
        ParseChunk(job(0), &parsing.results[0]);
      }
    }
    std::swap(pending, parsing);
    have_pending = true;
  });
  if (have_pending) deliver(pending);
  line_ = last_row_line;
  rows_ += rows;
  out.rows = rows;
  report.done = bytes_read_;
  report.finished = true;
  if (progress) progress(report);
  return out;
}

}  // namespace magcal::io
