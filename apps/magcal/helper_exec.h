#pragma once
// Helper programs of the command line that only some commands need (the report's drawing
// libraries: Cairo, fontconfig, freetype), run when such a command runs, so that the `magcal`
// executable itself links none of them and starts in a few milliseconds (it can then be linked
// statically).
#include <string>
#include <vector>

namespace magcal::cli {

/// Replaces the running process with the helper program `file` (execv), giving it `args` as its
/// argv (args[0] is replaced by the helper's path). The helper is looked up beside the running
/// executable (the build tree), then in the installed helper directory
/// (MAGCAL_HELPER_RELATIVE_DIR from the executable's directory). Buffered output is flushed
/// first. Returns only by throwing std::runtime_error naming the places tried and the reasons.
[[noreturn]] void ExecHelper(const std::string& file, std::vector<std::string> args);

}  // namespace magcal::cli
