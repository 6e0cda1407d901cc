#pragma once
// Fixed-point text of a double with a given number of decimals, byte for byte what AppendNumber
// (std::to_chars, chars_format::fixed) writes, several times faster for the magnitudes a
// calibrated CSV holds: the exact binary value rounded half to even at the last decimal, in
// 64-bit (else 128-bit) integer arithmetic.

#include <string>

namespace magcal::io {

/// Appends `v` with `decimals` digits after the point, exactly as AppendNumber(out, v,
/// decimals) does (which it hands over to for decimals outside 0..12, non-finite values,
/// |v| ≥ 2^52, and some with |v| × 10^decimals ≥ 2^64).
void AppendFixed(std::string* out, double v, int decimals);

/// Room WriteFixed needs at `p`, bytes.
inline constexpr int kFixedNumberMaxChars = 64;
/// As AppendFixed, written at `p` (kFixedNumberMaxChars bytes of room); returns the end.
char* WriteFixed(char* p, double v, int decimals);

}  // namespace magcal::io
