#pragma once
// Numbers as text, for messages, reports and files: the one set of formatters (every module
// formats through these, so "48500" reads the same in an error, a summary and a report).

#include <string>

namespace magcal {

/// `v` with at most `significant_digits` significant digits (1..17), printf "%g" style:
/// FormatSignificant(48512.3, 4) = "4.851e+04", FormatSignificant(0.25) = "0.25".
std::string FormatSignificant(double v, int significant_digits = 6);

/// `v` with exactly `decimals` digits after the point (0..17), printf "%.Nf" style:
/// FormatFixed(70.46, 1) = "70.5".
std::string FormatFixed(double v, int decimals);

/// The shortest text that reads back as exactly `v` (std::to_chars round trip): for files
/// that are read again. "nan", "inf", "-inf" for the non-finite values.
std::string FormatShortest(double v);

}  // namespace magcal
