#pragma once
// Whether the tests run in continuous integration (the environment variable CI is "true", as CI
// services and .ci/run set it): there, a missing optional test input is a failure, not a skip.

#include <cstdlib>
#include <string_view>

namespace magcal::testing {

inline bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string_view(ci) == "true";
}

}  // namespace magcal::testing
