// CsvReader::ReadLineBlocks: the remaining input in blocks of whole lines, unparsed, with the
// next block read into a second buffer while the caller works on the current one.
#include <cstring>
#include <exception>
#include <thread>
#include <utility>

#include "csv_cells.h"
#include "magcal/io/csv_reader.h"

namespace magcal::io {
using csv_detail::CountLines;

void CsvReader::ReadLineBlocks(const CsvLineSink& sink) {
  Buffer other;  // holds the block the sink reads while the next is read into buffer_
  // The hash of a block may still be reading `other` (Refill with hash_lags joins it only after
  // its read): joined before `other` goes, also when that read fails.
  struct HashJoin {
    JoiningThread& hash;
    ~HashJoin() {
      if (hash.thread.joinable()) hash.thread.join();
    }
  } hash_join{hash_thread_};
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
    // The partial last line goes to the front of the other buffer, which becomes the read
    // buffer; the block stays where it is, in `other`, for the sink.
    if (other.size() < buffer_.size()) other.Grow(buffer_.size(), 0);
    std::memcpy(other.data(), stop, tail);
    std::swap(buffer_.bytes, other.bytes);
    std::swap(buffer_.capacity, other.capacity);
    begin_ = 0;
    end_ = tail;
    std::exception_ptr read_error;
    {
      JoiningThread reader;  // joined before the locals it writes go (also if the sink throws)
      reader.thread = std::thread([this, &read_error, start, stop] {
        physical_line_ += CountLines(start, stop);  // the sink does not read it
        try {
          Refill(/*hash_lags=*/true);  // the last block's bytes, still hashed, are in `other`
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
