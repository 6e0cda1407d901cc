#pragma once
// SHA-256 of files and byte streams (OpenSSL's libcrypto), for the calibration's provenance.

#include <memory>
#include <string>
#include <string_view>

namespace magcal::io {

/// Incremental SHA-256. Thread-safety: Update mutates; one thread at a time per object.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(std::string_view bytes);
  /// Lowercase hex digest (64 characters). The object may not be updated afterwards.
  std::string FinalHex();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Lowercase hex SHA-256 of a file's bytes. Throws InputError if it cannot be read.
std::string Sha256HexOfFile(const std::string& path);

}  // namespace magcal::io
