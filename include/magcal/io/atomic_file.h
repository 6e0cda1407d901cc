#pragma once
// An output file that appears only when complete: written to a temporary file beside the target
// and renamed over it by Commit(). If Commit() is never reached (an error, an exception), the
// destructor deletes the temporary, so a failing command never leaves a half-written file.
// An existing target that is not a regular file (/dev/null, a FIFO) is written in place, and a
// symbolic link is followed (the file it names is replaced, the link kept).

#include <cstdio>
#include <string>
#include <string_view>

namespace magcal::io {

/// Thread-safety: one object is written by one thread at a time (Write and Commit mutate it).
class AtomicOutputFile {
 public:
  /// Creates the temporary beside `path` ("-" writes straight to stdout, which cannot be undone).
  /// Throws InputError if the directory is not writable.
  explicit AtomicOutputFile(const std::string& path);
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  /// Buffered write. Throws InputError on a write error (e.g. a full disk).
  void Write(std::string_view bytes);
  /// Flushes, closes and renames the temporary to the target. Throws InputError on failure (the
  /// temporary is then removed).
  void Commit();
  /// Deletes the temporary now (the destructor does the same if Commit() was not called).
  void Abandon();

  const std::string& path() const { return path_; }
  bool is_stdout() const { return stdout_; }

 private:
  std::string path_;
  std::string target_;  // path_ with a symbolic link resolved
  std::string temp_path_;
  std::FILE* file_ = nullptr;
  bool stdout_ = false;
  bool direct_ = false;  // written in place (not a regular file)
  bool done_ = false;
};

}  // namespace magcal::io
