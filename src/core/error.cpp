#include "magcal/core/error.h"

namespace magcal {
namespace {

std::string Format(const std::string& message, const std::string& file, std::size_t line,
                   const std::string& column) {
  std::string out;
  if (!file.empty()) {
    out += file;
    if (line > 0) {
      out += ':';
      out += std::to_string(line);
    }
    out += ": ";
  } else if (line > 0) {
    out += "line ";
    out += std::to_string(line);
    out += ": ";
  }
  if (!column.empty()) {
    out += "column ";
    out += column;
    out += ": ";
  }
  out += message;
  return out;
}

}  // namespace

InputError::InputError(const std::string& message, std::string file, std::size_t line,
                       std::string column)
    : std::runtime_error(Format(message, file, line, column)),
      message_(message),
      file_(std::move(file)),
      line_(line),
      column_(std::move(column)) {}

}  // namespace magcal
