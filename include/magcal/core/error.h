#pragma once
// The one error type for bad input (files, flags, values a caller passed).
// Numerical outcomes are not errors: they are reported in a Summary with a status.

#include <cstddef>
#include <stdexcept>
#include <string>

namespace magcal {

/// Bad input: a malformed file, a missing column, a value out of range, an inconsistent call.
/// `what()` reads "FILE:LINE: column COLUMN: MESSAGE", leaving out the parts that are unknown,
/// so a user can go straight to the offending place.
class InputError : public std::runtime_error {
 public:
  /// @param message what is wrong and, where possible, what was expected.
  /// @param file    the file (or "<stdin>", or a flag name such as "--lat"); empty if none.
  /// @param line    1-based line number in `file`; 0 if not applicable.
  /// @param column  the column's name or 1-based number; empty if not applicable.
  explicit InputError(const std::string& message, std::string file = {}, std::size_t line = 0,
                      std::string column = {});

  const std::string& message() const { return message_; }
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  const std::string& column() const { return column_; }

 private:
  std::string message_;
  std::string file_;
  std::size_t line_;
  std::string column_;
};

}  // namespace magcal
