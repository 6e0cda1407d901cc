#pragma once
// JSON parsing with limits, for every JSON reader: nesting depth and size are bounded (a deeply
// nested value cannot exhaust the stack of the code that walks it), and every error names the
// file, line and column, quoting at most a short escaped excerpt.

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace magcal::io {

/// Deepest nesting of arrays and objects accepted (magcal's own files nest at most 4 levels).
inline constexpr std::size_t kMaxJsonDepth = 64;

/// Parses `text` as one JSON value. Throws InputError naming `source`, the line and the column
/// for malformed JSON, nesting deeper than `max_depth`, or a number that overflows a double.
nlohmann::json ParseJsonBounded(std::string_view text, const std::string& source,
                                std::size_t max_depth = kMaxJsonDepth);

/// ParseJsonBounded keeping the objects' key order.
nlohmann::ordered_json ParseOrderedJsonBounded(std::string_view text, const std::string& source,
                                               std::size_t max_depth = kMaxJsonDepth);

/// Reads `path` ("-" for standard input) in one pass, at most kMaxJsonFileBytes, and parses it
/// with ParseJsonBounded. `what` names the file in messages ("calibration file"). Empty input is
/// an error.
nlohmann::json ReadJsonFileBounded(const std::string& path, const std::string& what);

}  // namespace magcal::io
