// A read-only window onto a regular file, mapped from the page cache.
#pragma once

#include <cstddef>
#include <cstdint>

namespace magcal::io::csv_detail {

/// A byte range [offset(), offset() + size()) of a regular file, mapped read-only.
///
/// Why: read() into a buffer costs a copy of every byte and, for each fresh buffer page, a zeroed
/// page from the kernel; a mapping hands the page-cache pages over as they are. The window slides
/// forward through the file (Slide), so that at most one window's pages are resident at a time
/// however large the file is.
///
/// Invariant: size() > 0 once Slide has succeeded; offset() is a multiple of the page size.
/// The file must not shrink while it is mapped (a read past its new end raises SIGBUS); the
/// reader takes this risk only for regular files, where a concurrent truncation is the same
/// hazard as for any program that maps its input.
class FileWindow {
 public:
  /// `fd`: an open descriptor of a regular file (not owned); `file_bytes`: its size, bytes.
  FileWindow(int fd, std::uint64_t file_bytes) : fd_(fd), file_bytes_(file_bytes) {}
  ~FileWindow();
  FileWindow(const FileWindow&) = delete;
  FileWindow& operator=(const FileWindow&) = delete;

  /// Maps a new window that starts at or before file offset `keep` (rounded down to a page) and
  /// holds at least `min_bytes` bytes past `keep`, or up to the end of the file if that is nearer;
  /// the old window is unmapped. A tail shorter than half a window is taken into this one.
  /// Returns false (nothing mapped) if `keep` is at or past the end of the file; throws
  /// std::system_error if the mapping fails.
  bool Slide(std::uint64_t keep, std::size_t min_bytes);

  const char* data() const { return data_; }
  std::size_t size() const { return size_; }
  std::uint64_t offset() const { return offset_; }
  std::uint64_t file_bytes() const { return file_bytes_; }
  /// True when the window reaches the end of the file (as it was sized at construction).
  bool at_end() const { return offset_ + size_ >= file_bytes_; }

 private:
  void Unmap();

  int fd_;
  std::uint64_t file_bytes_;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  std::uint64_t offset_ = 0;
};

}  // namespace magcal::io::csv_detail
