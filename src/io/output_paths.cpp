#include "magcal/io/output_paths.h"

#include <sys/stat.h>

#include <filesystem>

#include "magcal/core/error.h"
#include "magcal/io/atomic_file.h"

namespace magcal::io {
namespace {

namespace fs = std::filesystem;

struct Identity {
  bool exists = false;
  bool regular = false;
  dev_t dev = 0;
  ino_t ino = 0;
  std::string path;  // absolute, normalised
};

Identity IdentityOf(const std::string& name) {
  Identity id;
  struct stat st {};
  if (::stat(name.c_str(), &st) == 0) {
    id.exists = true;
    id.regular = S_ISREG(st.st_mode);
    id.dev = st.st_dev;
    id.ino = st.st_ino;
  }
  std::error_code ec;
  id.path = fs::weakly_canonical(fs::absolute(name, ec), ec).lexically_normal().string();
  return id;
}

bool Skipped(const std::string& name) { return name.empty() || name == "-"; }

}  // namespace

void CheckOutputPaths(const std::vector<std::string>& outputs,
                      const std::vector<std::string>& inputs) {
  std::vector<std::pair<std::string, Identity>> seen;
  for (const std::string& out : outputs) {
    if (Skipped(out)) continue;
    const Identity o = IdentityOf(out);
    if (o.exists && !o.regular) continue;
    for (const std::string& in : inputs) {
      if (Skipped(in)) continue;
      const Identity i = IdentityOf(in);
      if (o.exists && i.exists && o.dev == i.dev && o.ino == i.ino) {
        throw InputError("the output is also an input (" + in +
                             "): refusing to write over it; choose another output file",
                         out);
      }
    }
    for (const auto& [name, s] : seen) {
      const bool same = o.exists && s.exists ? (o.dev == s.dev && o.ino == s.ino) : o.path == s.path;
      if (same) {
        throw InputError("two outputs are the same file (" + name +
                             "): one would replace the other; give them different names",
                         out);
      }
    }
    seen.emplace_back(out, o);
  }
}

void CommitAll(const std::vector<AtomicOutputFile*>& files) {
  try {
    for (AtomicOutputFile* f : files) {
      if (f) f->Finish();
    }
  } catch (...) {
    for (AtomicOutputFile* f : files) {
      if (f) f->Abandon();
    }
    throw;
  }
  for (AtomicOutputFile* f : files) {
    if (f) f->Commit();
  }
}

}  // namespace magcal::io
