#include "helper_exec.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <system_error>

#ifndef MAGCAL_HELPER_RELATIVE_DIR
#define MAGCAL_HELPER_RELATIVE_DIR "../libexec/magcal"
#endif

namespace magcal::cli {

void ExecHelper(const std::string& file, std::vector<std::string> args) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  std::vector<std::filesystem::path> places;
  if (!ec) {
    places.push_back(exe.parent_path() / file);
    places.push_back(exe.parent_path() / MAGCAL_HELPER_RELATIVE_DIR / file);
  }
  if (args.empty()) args.emplace_back();
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  std::string tried;
  for (const auto& p : places) {
    args[0] = p.string();
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(p.c_str(), argv.data());  // returns only on failure
    tried += "\n  " + p.string() + ": " + std::strerror(errno);
  }
  throw std::runtime_error("cannot run the program " + file +
                           " this command needs (is magcal installed completely?); tried:" + tried);
}

}  // namespace magcal::cli
