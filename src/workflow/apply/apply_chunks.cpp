#include "apply/apply_chunks.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <exception>
#include <optional>
#include <string_view>
#include <thread>
#include <vector>

#include "magcal/io/csv_row_cursor.h"

namespace magcal::workflow::detail {
namespace {

// What one chunk of lines gave.
struct ChunkResult {
  OutputBuffer text;  // its output lines
  RowState state;
  std::size_t lines = 0;            // physical lines of the chunk read
  std::optional<InputError> error;  // the first bad row, its line counted within the chunk
  std::exception_ptr failure;       // anything else
};

// `text` (whole lines) cut just after a line end every `chunk_bytes` or so.
std::vector<std::string_view> Cut(std::string_view text, std::size_t chunk_bytes) {
  std::vector<std::string_view> chunks;
  const char* p = text.data();
  const char* const end = p + text.size();
  while (p < end) {
    const char* stop = end;
    if (static_cast<std::size_t>(end - p) > chunk_bytes) {
      const char* from = p + chunk_bytes - 1;
      const void* nl = std::memchr(from, '\n', static_cast<std::size_t>(end - from));
      if (nl) stop = static_cast<const char*>(nl) + 1;
    }
    chunks.emplace_back(p, static_cast<std::size_t>(stop - p));
    p = stop;
  }
  return chunks;
}

void ProcessChunk(const ApplyPlan& plan, const io::CsvReader& in, const std::vector<int>& columns,
                  std::string_view text, ChunkResult* r) {
  r->text.clear();  // its memory is kept from the last block
  r->text.reserve(text.size() + text.size() / 4 + 4096);
  r->state = RowState(plan);
  r->error.reset();
  r->failure = nullptr;
  io::CsvRowCursor rows(in, text, 0, columns);
  try {
    while (rows.Next()) {
      const Eigen::Vector3d raw = ReadRaw(plan, rows, &r->state);
      CorrectRow(plan, rows, raw, &r->state, &r->text);
    }
  } catch (const InputError& e) {
    r->error = e;
  } catch (...) {
    r->failure = std::current_exception();
  }
  r->lines = rows.lines();
}

class Pipeline {
 public:
  Pipeline(const ApplyPlan& plan, const io::CsvReader& in, io::AtomicOutputFile& out,
           const ChunkSettings& settings)
      : plan_(plan),
        in_(in),
        out_(out),
        settings_(settings),
        columns_(plan.Columns()),
        total_(plan) {}

  void Block(const io::CsvLineBlock& block);
  RowState& total() { return total_; }

 private:
  void Merge(ChunkResult& r, std::size_t* lines_before);

  const ApplyPlan& plan_;
  const io::CsvReader& in_;
  io::AtomicOutputFile& out_;
  const ChunkSettings& settings_;
  const std::vector<int> columns_;
  std::vector<ChunkResult> results_;  // reused from block to block (their memory is mapped)
  RowState total_;
};

// Chunk `r`, the next in file order after `*lines_before` physical lines: the unit check when
// its rows complete the first kCheckRows, then its first error, else its lines written.
void Pipeline::Merge(ChunkResult& r, std::size_t* lines_before) {
  RowState& t = total_;
  const std::vector<double>& mags = r.state.first_mags;
  for (std::size_t j = 0; j < mags.size() && t.rows_in + j < kCheckRows; ++j) {
    t.first_mags.push_back(mags[j]);
    if (t.rows_in + j + 1 == kCheckRows) CheckUnits(plan_, in_.source(), &t.first_mags);
  }
  if (r.failure) std::rethrow_exception(r.failure);
  if (r.error) {
    const InputError& e = *r.error;
    throw InputError(e.message(), e.file(), e.line() > 0 ? *lines_before + e.line() : 0,
                     e.column());
  }
  out_.Write(r.text.view());
  t.rows_in += r.state.rows_in;
  t.rows_out += r.state.rows_out;
  t.outside += r.state.outside;
  t.gap += r.state.gap;
  *lines_before += r.lines;
}

// The chunks of a block go to whichever thread is free; this thread also writes each chunk,
// in order, as soon as it and those before it are done.
void Pipeline::Block(const io::CsvLineBlock& block) {
  const std::vector<std::string_view> chunks = Cut(block.text, settings_.chunk_bytes);
  const std::size_t n = chunks.size();
  if (results_.size() < n) results_.resize(n);
  std::vector<std::atomic<bool>> done(n);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  auto run = [&](std::size_t i) {
    ProcessChunk(plan_, in_, columns_, chunks[i], &results_[i]);
    done[i].store(true, std::memory_order_release);
    done[i].notify_one();
  };
  std::vector<std::jthread> helpers;  // joined before the state they share goes
  const std::size_t extra = std::min(static_cast<std::size_t>(settings_.threads) - 1, n - 1);
  for (std::size_t k = 0; k < extra; ++k) {
    helpers.emplace_back([&] {
      for (std::size_t i = 0; !stop.load() && (i = next.fetch_add(1)) < n;) run(i);
    });
  }
  std::size_t lines = block.lines_before;
  try {
    for (std::size_t written = 0; written < n;) {
      if (done[written].load(std::memory_order_acquire)) {
        Merge(results_[written++], &lines);
        continue;
      }
      const std::size_t i = next.fetch_add(1);
      if (i < n) {
        run(i);
      } else {
        done[written].wait(false, std::memory_order_acquire);
      }
    }
  } catch (...) {
    stop = true;  // the helpers finish the chunk they hold, take no more
    throw;
  }
  if (settings_.progress) {
    Progress p;
    p.phase = "applying to " + in_.source();
    p.done = block.end_offset;
    p.total = in_.input_size();
    settings_.progress(p);
  }
}

}  // namespace

RowState ApplyInChunks(const ApplyPlan& plan, io::CsvReader& in, io::AtomicOutputFile& out,
                       const ChunkSettings& settings) {
  if (settings.threads < 1 || settings.chunk_bytes < 1) {
    throw std::logic_error("ApplyInChunks: threads and chunk_bytes must be >= 1");
  }
  Pipeline pipeline(plan, in, out, settings);
  in.ReadLineBlocks([&pipeline](const io::CsvLineBlock& block) { pipeline.Block(block); });
  if (settings.progress) {
    Progress p;
    p.phase = "applying to " + in.source();
    p.done = in.bytes_read();
    p.total = in.input_size();
    p.finished = true;
    settings.progress(p);
  }
  return std::move(pipeline.total());
}

}  // namespace magcal::workflow::detail
