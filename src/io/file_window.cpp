#include "file_window.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <system_error>

namespace magcal::io::csv_detail {

FileWindow::~FileWindow() { Unmap(); }

void FileWindow::Unmap() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
  data_ = nullptr;
  size_ = 0;
}

bool FileWindow::Slide(std::uint64_t keep, std::size_t min_bytes) {
  if (keep >= file_bytes_) return false;
  const auto page = static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
  const std::uint64_t start = keep / page * page;
  std::uint64_t bytes = (keep - start) + std::max<std::uint64_t>(min_bytes, 1);
  bytes = (bytes + page - 1) / page * page;
  // The rest of the file when it is within half a window more: no short last window.
  if (file_bytes_ - start <= bytes + bytes / 2) bytes = file_bytes_ - start;
  // MAP_POPULATE maps every page of the window in one call instead of one fault per 16 pages,
  // and reads ahead whatever is not yet in the page cache.
  void* p =
      ::mmap(nullptr, bytes, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd_, static_cast<off_t>(start));
  if (p == MAP_FAILED) throw std::system_error(errno, std::generic_category(), "mmap");
  ::madvise(p, bytes, MADV_SEQUENTIAL);
  Unmap();
  data_ = static_cast<const char*>(p);
  size_ = static_cast<std::size_t>(bytes);
  offset_ = start;
  return true;
}

}  // namespace magcal::io::csv_detail
