#pragma once
// Trimming and splitting text from files and flags: one definition each, for the CSV reader,
// the unit vocabulary, the flight-log and TLE readers and the command line.

#include <string>
#include <string_view>
#include <vector>

namespace magcal {

/// True for the blanks a CSV cell or a unit may be padded with: space and tab.
inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

/// `s` without leading and trailing blanks (space, tab).
std::string_view TrimBlanks(std::string_view s);

/// `s` without leading and trailing white space (std::isspace in the C locale: space, tab, CR,
/// LF, VT, FF), as a TLE line written on another system may carry.
std::string_view TrimSpace(std::string_view s);

/// "a, b,,c" -> {"a", "b", "c"}: the items between `separator`s, blanks trimmed, empty ones
/// dropped ("" -> {}).
std::vector<std::string> SplitList(std::string_view text, char separator = ',');

}  // namespace magcal
