#include "plugin_loader.h"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <vector>

#ifndef MAGCAL_PLUGIN_RELATIVE_DIR
#define MAGCAL_PLUGIN_RELATIVE_DIR "../lib/magcal"
#endif

namespace magcal::cli {

void* LoadPluginSymbol(const std::string& file, const char* symbol) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  std::vector<std::filesystem::path> places;
  if (!ec) {
    places.push_back(exe.parent_path() / file);
    places.push_back(exe.parent_path() / MAGCAL_PLUGIN_RELATIVE_DIR / file);
  }
  std::string tried;
  for (const auto& p : places) {
    if (void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL)) {
      if (void* s = ::dlsym(handle, symbol)) return s;
      tried += "\n  " + p.string() + ": no symbol " + symbol;
      continue;
    }
    const char* why = ::dlerror();
    tried += "\n  " + p.string() + ": " + (why ? why : "cannot load");
  }
  throw std::runtime_error("cannot load the module " + file +
                           " this command needs (is magcal installed completely?); tried:" +
                           tried);
}

}  // namespace magcal::cli
