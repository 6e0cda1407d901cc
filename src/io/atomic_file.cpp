#include "magcal/io/atomic_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "magcal/core/error.h"

namespace magcal::io {

AtomicOutputFile::AtomicOutputFile(const std::string& path) : path_(path) {
  if (path.empty()) throw InputError("empty output file name", "-o");
  if (path == "-") {
    stdout_ = true;
    file_ = stdout;
    return;
  }
  // An existing target that is not a regular file (a device such as /dev/null, a FIFO, a
  // socket) is written in place: renaming over it would replace it. A symbolic link is resolved
  // so that the file it points to is replaced, not the link.
  std::string target = path;
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    char* real = ::realpath(path.c_str(), nullptr);
    if (real) {
      target = real;
      std::free(real);
    }
  }
  if (::stat(target.c_str(), &st) == 0) {
    if (S_ISDIR(st.st_mode)) throw InputError("the output is a directory, expected a file", path);
    if (!S_ISREG(st.st_mode)) {
      file_ = std::fopen(target.c_str(), "wb");
      if (!file_) {
        throw InputError(std::string("cannot open the output: ") + std::strerror(errno), path);
      }
      direct_ = true;
      return;
    }
  }
  target_ = target;
  const std::size_t slash = target.rfind('/');
  const std::string dir = slash == std::string::npos ? std::string() : target.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? target : target.substr(slash + 1);
  if (base.empty()) throw InputError("the output name is a directory, expected a file", path);
  std::string templ = dir + "." + base + ".tmp.XXXXXX";
  const int fd = ::mkstemp(templ.data());
  if (fd < 0) {
    throw InputError(std::string("cannot create the output file: ") + std::strerror(errno), path);
  }
  // mkstemp creates 0600; give the file the permissions a normal create would (0666 & ~umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  temp_path_ = templ;
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    ::close(fd);
    ::unlink(temp_path_.c_str());
    throw InputError(std::string("cannot open the output file: ") + std::strerror(errno), path);
  }
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!done_) Abandon();
}

void AtomicOutputFile::Write(std::string_view bytes) {
  if (done_ || finished_) throw InputError("internal: write after commit", path_);
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    const std::string why = std::strerror(errno);
    Abandon();
    throw InputError("write error: " + why, stdout_ ? "<stdout>" : path_);
  }
}

void AtomicOutputFile::Finish() {
  if (done_ || finished_) return;
  finished_ = true;
  const bool flushed = std::fflush(file_) == 0;
  const bool closed = stdout_ || std::fclose(file_) == 0;
  const std::string why = std::strerror(errno);
  if (!stdout_) file_ = nullptr;
  if (flushed && closed) return;
  if (!stdout_ && !direct_) ::unlink(temp_path_.c_str());
  done_ = true;
  throw InputError("write error: " + why, stdout_ ? "<stdout>" : path_);
}

void AtomicOutputFile::Commit() {
  if (done_) return;
  Finish();
  done_ = true;
  if (stdout_ || direct_) return;
  if (std::rename(temp_path_.c_str(), target_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(temp_path_.c_str());
    throw InputError("cannot write the output file: " + why, path_);
  }
}

void AtomicOutputFile::Abandon() {
  if (done_) return;
  done_ = true;
  if (stdout_) {
    if (!finished_) std::fflush(file_);
    return;
  }
  if (file_) std::fclose(file_);  // a device or FIFO: what was written cannot be taken back
  file_ = nullptr;
  if (!direct_) ::unlink(temp_path_.c_str());
}

}  // namespace magcal::io
