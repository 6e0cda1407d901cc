#pragma once
// Helpers shared by the report tests: temporary directories, file text, Markdown table parsing.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace magcal::report::testing {

inline std::filesystem::path TempDir(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("magcal_test_report_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Cells of a Markdown pipe-table line ("| a | b |" -> {"a", "b"}), "\|" unescaped.
inline std::vector<std::string> SplitRow(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  bool started = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '\\' && i + 1 < line.size() && line[i + 1] == '|') {
      cell += '|';
      ++i;
    } else if (line[i] == '|') {
      if (started) {
        const auto b = cell.find_first_not_of(' '), e = cell.find_last_not_of(' ');
        cells.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
      }
      started = true;
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return cells;
}

/// The Markdown table whose header's first cell is `first_header`: header row then data rows.
inline std::vector<std::vector<std::string>> FindTable(const std::string& markdown,
                                                       const std::string& first_header) {
  std::vector<std::vector<std::string>> table;
  std::istringstream in(markdown);
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    if (!inside) {
      if (line.rfind("|", 0) == 0) {
        const auto cells = SplitRow(line);
        if (!cells.empty() && cells[0] == first_header) {
          inside = true;
          table.push_back(cells);
          std::getline(in, line);  // the alignment row
        }
      }
    } else {
      if (line.rfind("|", 0) != 0) break;
      table.push_back(SplitRow(line));
    }
  }
  return table;
}

/// Number of fractional digits of a printed decimal ("1.2345" -> 4, "12" -> 0).
inline int Decimals(const std::string& text) {
  const auto dot = text.find('.');
  return dot == std::string::npos ? 0 : static_cast<int>(text.size() - dot - 1);
}

}  // namespace magcal::report::testing
