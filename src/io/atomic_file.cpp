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
  const std::size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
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
  if (done_) throw InputError("internal: write after commit", path_);
  if (bytes.empty()) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    const std::string why = std::strerror(errno);
    Abandon();
    throw InputError("write error: " + why, stdout_ ? "<stdout>" : path_);
  }
}

void AtomicOutputFile::Commit() {
  if (done_) return;
  if (stdout_) {
    const bool ok = std::fflush(file_) == 0;
    done_ = true;
    if (!ok) throw InputError(std::string("write error: ") + std::strerror(errno), "<stdout>");
    return;
  }
  const bool flushed = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!flushed || !closed || std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(temp_path_.c_str());
    done_ = true;
    throw InputError("cannot write the output file: " + why, path_);
  }
  done_ = true;
}

void AtomicOutputFile::Abandon() {
  if (done_) return;
  done_ = true;
  if (stdout_) {
    std::fflush(file_);
    return;
  }
  if (file_) std::fclose(file_);
  file_ = nullptr;
  ::unlink(temp_path_.c_str());
}

}  // namespace magcal::io
