#pragma once
// The kernel's flags for the mapping that contains an address ("hg": advised for transparent
// huge pages), read from /proc/self/smaps, for the tests of the huge-page helpers.
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

namespace magcal::testing {

/// The VmFlags line of the mapping that contains `address` ("" if none, or no /proc).
inline std::string VmFlagsAt(std::uintptr_t address) {
  std::ifstream smaps("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(smaps, line)) {
    std::uintptr_t lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
      inside = lo <= address && address < hi;
    } else if (inside && line.rfind("VmFlags:", 0) == 0) {
      return line;
    }
  }
  return "";
}

}  // namespace magcal::testing
