#pragma once
// Shared by the fuzz targets: the input as text, scratch files for readers that take a path,
// and the rule every target follows: magcal::InputError is the expected way to refuse input;
// anything else escaping (another exception, a crash, a sanitizer report, a leak, a timeout, an
// allocation beyond libFuzzer's limit) is a finding.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "magcal/core/error.h"

namespace magcal::fuzz {

inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// A file in the temp directory, unique to this process, rewritten for each input.
class ScratchFile {
 public:
  explicit ScratchFile(const char* name) {
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::string(tmp && *tmp ? tmp : "/tmp") + "/magcal_fuzz_" +
            std::to_string(::getpid()) + "_" + name;
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  const std::string& Write(std::string_view bytes) const {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    if (f) {
      std::fwrite(bytes.data(), 1, bytes.size(), f);
      std::fclose(f);
    }
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// Runs `f`; an InputError is an accepted outcome.
template <class F>
void Refusable(F&& f) {
  try {
    f();
  } catch (const magcal::InputError&) {
  }
}

}  // namespace magcal::fuzz
