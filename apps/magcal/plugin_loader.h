#pragma once
// Shared modules of the command line that only some commands need (the report's drawing
// libraries), loaded when such a command runs instead of at every start.
#include <string>

namespace magcal::cli {

/// The address of `symbol` in the module `file`, looked up beside the running executable (the
/// build tree), then in the installed module directory (MAGCAL_PLUGIN_RELATIVE_DIR from the
/// executable's directory). The module stays loaded until the process ends. Throws
/// std::runtime_error naming the places tried and the loader's reason if it is not found.
void* LoadPluginSymbol(const std::string& file, const char* symbol);

}  // namespace magcal::cli
