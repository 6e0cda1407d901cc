// CsvReader::ReadLineBlocks: the remaining input in blocks of whole lines, unparsed, with the
// next block read into another buffer while the caller works on the current one.
#include <array>
#include <cstdint>
#include <cstring>
#include <exception>
#include <thread>
#include <utility>

#include "async_sha256.h"
#include "csv_cells.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
using csv_detail::CountLines;

void CsvReader::ReadLineBlocks(const CsvLineSink& sink) {
  // The blocks read before, each kept until the hash has passed it: the sink's block, and up to
  // kSpares - 1 earlier ones, so that the hash (sequential, on its own thread) can trail the
  // parse by that many blocks instead of holding up each one. A spare is allocated only when
  // every spare held is still being hashed (without a hash, one spare is all that is used).
  constexpr std::size_t kSpares = 3;
  struct Spare {
    Buffer buffer;
    std::uint64_t end = 0;  // stream offset just past the bytes it holds
  };
  std::array<Spare, kSpares> spares;  // the first `held` are in use
  std::size_t held = 0;
  // The hash may still be reading the spares: drained before they go, also on an exception.
  struct DrainHash {
    detail::AsyncSha256* hasher;
    ~DrainHash() {
      if (hasher) hasher->Drain();
    }
  } drain{hasher_.get()};
  // The buffer the next block is read into: the one holding the oldest block if the hash has
  // passed it (or there is no hash), else a new one while fewer than kSpares are held, else
  // the oldest once the hash has passed it.
  auto next_spare = [&]() -> Spare& {
    Spare* oldest = nullptr;
    for (std::size_t i = 0; i < held; ++i) {
      if (!oldest || spares[i].end < oldest->end) oldest = &spares[i];
    }
    const std::uint64_t hashed = hasher_ ? hasher_->hashed() : bytes_read_;
    if (oldest && (oldest->end <= hashed || held == kSpares)) {
      if (hasher_) hasher_->WaitFor(oldest->end);
      return *oldest;
    }
    return spares[held++];
  };
  for (;;) {
    const char* start = buffer_.data() + begin_;
    const char* stop = buffer_.data() + end_;
    if (!eof_) {
      const void* last = memrchr(start, '\n', end_ - begin_);
      if (!last) {
        if (end_ - begin_ > options_.max_line_bytes + 1) ThrowLineTooLong();
        Refill();  // grows the buffer if one line fills it
        continue;
      }
      stop = static_cast<const char*>(last) + 1;
    }
    if (stop == start) break;  // the end of the input
    const std::size_t bytes = static_cast<std::size_t>(stop - start);
    const std::size_t tail = static_cast<std::size_t>(buffer_.data() + end_ - stop);
    const CsvLineBlock block{std::string_view(start, bytes), physical_line_, bytes_read_ - tail};
    if (eof_) {  // the last block: nothing more to read
      begin_ = end_;
      sink(block);
      physical_line_ += CountLines(start, stop);
      break;
    }
    // The partial last line goes to the front of a spare, which becomes the read buffer; the
    // block stays where it is, in the buffer that becomes that spare, for the sink.
    Spare& spare = next_spare();
    if (spare.buffer.size() < buffer_.size()) spare.buffer.Grow(buffer_.size(), 0);
    std::memcpy(spare.buffer.data(), stop, tail);
    std::swap(buffer_.bytes, spare.buffer.bytes);
    std::swap(buffer_.capacity, spare.buffer.capacity);
    spare.end = bytes_read_;
    begin_ = 0;
    end_ = tail;
    std::exception_ptr read_error;
    {
      JoiningThread reader;  // joined before the locals it writes go (also if the sink throws)
      reader.thread = std::thread([this, &read_error, start, stop] {
        physical_line_ += CountLines(start, stop);  // the sink does not read it
        try {
          Refill(/*hash_lags=*/true);  // next_spare waited for the hash to leave buffer_
        } catch (...) {
          read_error = std::current_exception();
        }
      });
      sink(block);
    }
    if (read_error) std::rethrow_exception(read_error);
  }
  fields_.clear();
  row_text_ = {};
}

}  // namespace magcal::io
