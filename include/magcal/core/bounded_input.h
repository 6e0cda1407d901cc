#pragma once
// Bounded reading of whole files and bounded quoting of input in messages: no reader grows
// without limit on an endless input (/dev/zero, a FIFO that never closes) and no message echoes
// megabytes of someone's file.

#include <cstddef>
#include <string>
#include <string_view>

namespace magcal {

/// Size limits of the whole-file readers (docs/cli.md, "Input limits").
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t{16} << 20;   ///< calibration, config
inline constexpr std::size_t kMaxModelFileBytes = std::size_t{16} << 20;  ///< IGRF text/SHC/COF
inline constexpr std::size_t kMaxTleFileBytes = std::size_t{64} << 20;    ///< TLE files
inline constexpr std::size_t kMaxTextLineBytes = std::size_t{1} << 20;    ///< one line of those

/// Reads a whole file (or standard input for "-") in one pass, so FIFOs and process substitution
/// work, and refuses one larger than `max_bytes` (read error, directory, too large: InputError
/// naming `path` and `what`, e.g. "calibration file"). Never reads more than max_bytes + 1 bytes.
std::string ReadFileBounded(const std::string& path, std::size_t max_bytes, const std::string& what);

/// Refuses (InputError naming `source` and the line number) a line longer than `max_bytes`.
void CheckLineLengths(std::string_view text, std::size_t max_bytes, const std::string& source);

/// A piece of input fit to quote in a message, in single quotes: at most `max_bytes` bytes of
/// `text` (cut at a UTF-8 boundary), control characters escaped (\n, \t, \xNN, and \' \\),
/// followed by "... (N bytes)" when cut.
std::string Excerpt(std::string_view text, std::size_t max_bytes = 48);

/// Byte count with a binary-prefix unit for limits in messages, e.g. "16 MiB".
std::string ByteSize(std::size_t bytes);

}  // namespace magcal
