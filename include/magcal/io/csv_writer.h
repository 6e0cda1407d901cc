#pragma once
// Fast CSV output: numbers with std::to_chars (shortest round-trip form, or fixed decimals).

#include <string>
#include <string_view>
#include <vector>

namespace magcal::io {

/// Appends `v` to `out`: the shortest text that reads back to the same double (decimals < 0), or
/// fixed-point with `decimals` digits after the point. Non-finite values are written as "nan".
void AppendNumber(std::string* out, double v, int decimals = -1);
/// Appends a field, quoted (with "" escapes) if it holds the delimiter, a quote or a line end.
void AppendField(std::string* out, std::string_view text, char delimiter = ',');
/// A header line "a,b,c\n".
std::string HeaderLine(const std::vector<std::string>& names, char delimiter = ',');

}  // namespace magcal::io
