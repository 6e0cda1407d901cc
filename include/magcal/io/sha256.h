#pragma once
// SHA-256 (FIPS 180-4) of files and byte streams, for the calibration's provenance.
// Self-contained: the x86 SHA extensions when the CPU has them, else portable code.

#include <memory>
#include <string>
#include <string_view>

namespace magcal::io {

/// Incremental SHA-256. Thread-safety: Update mutates; one thread at a time per object.
class Sha256 {
 public:
  /// The compression function: the fastest this CPU offers, or the portable one (for tests).
  enum class Implementation { kFastest, kPortable };
  explicit Sha256(Implementation implementation = Implementation::kFastest);
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::string_view bytes);
  /// Lowercase hex digest (64 characters). Once only; the object may not be updated afterwards
  /// (std::logic_error).
  std::string FinalHex();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Lowercase hex SHA-256 of a file's bytes. Throws InputError if it cannot be read.
std::string Sha256HexOfFile(const std::string& path);

}  // namespace magcal::io
