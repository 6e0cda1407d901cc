#include "magcal/report/document.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "magcal/core/error.h"

namespace magcal::report {
namespace {

std::string MarkdownCell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string ReadBinary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read the figure to embed it in the HTML summary", path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

Document& Document::Heading(int level, std::string text) {
  Block b;
  b.kind = Kind::kHeading;
  b.level = level < 1 ? 1 : level > 3 ? 3 : level;
  b.text = std::move(text);
  blocks_.push_back(std::move(b));
  return *this;
}

Document& Document::Paragraph(std::string text) {
  Block b;
  b.kind = Kind::kParagraph;
  b.text = std::move(text);
  blocks_.push_back(std::move(b));
  return *this;
}

Document& Document::List(std::vector<std::string> items) {
  Block b;
  b.kind = Kind::kList;
  b.items = std::move(items);
  blocks_.push_back(std::move(b));
  return *this;
}

Document& Document::AddTable(Table table) {
  for (const auto& row : table.rows) {
    if (row.size() != table.header.size()) {
      throw std::invalid_argument("document: a table row has " + std::to_string(row.size()) +
                                  " cells for " + std::to_string(table.header.size()) + " columns");
    }
  }
  Block b;
  b.kind = Kind::kTable;
  b.table = std::move(table);
  blocks_.push_back(std::move(b));
  return *this;
}

Document& Document::Image(std::string path, std::string caption) {
  Block b;
  b.kind = Kind::kImage;
  b.path = std::move(path);
  b.text = std::move(caption);
  blocks_.push_back(std::move(b));
  return *this;
}

std::string Document::ToMarkdown() const {
  std::string out;
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Kind::kHeading:
        out += std::string(static_cast<std::size_t>(b.level), '#') + " " + b.text + "\n\n";
        break;
      case Kind::kParagraph:
        out += b.text + "\n\n";
        break;
      case Kind::kList:
        for (const auto& item : b.items) out += "- " + item + "\n";
        out += "\n";
        break;
      case Kind::kTable: {
        const Table& t = b.table;
        out += "|";
        for (const auto& h : t.header) {
          out += ' ';
          out += MarkdownCell(h);
          out += " |";
        }
        out += "\n|";
        for (std::size_t c = 0; c < t.header.size(); ++c) {
          const bool right = c < t.numeric.size() && t.numeric[c];
          out += right ? " ---: |" : " --- |";
        }
        out += "\n";
        for (const auto& row : t.rows) {
          out += "|";
          for (const auto& cell : row) {
            out += ' ';
            out += MarkdownCell(cell);
            out += " |";
          }
          out += "\n";
        }
        out += "\n";
        break;
      }
      case Kind::kImage:
        out += "![" + MarkdownCell(b.text) + "](" + b.path + ")\n\n*" + b.text + "*\n\n";
        break;
    }
  }
  return out;
}

std::string Document::ToHtml(const std::string& title, const std::string& image_dir) const {
  std::string out =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
      HtmlEscape(title) +
      "</title>\n<style>\n"
      "body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; max-width: 1080px;"
      " margin: 2em auto; padding: 0 1em; color: #1a1a1a; line-height: 1.45; }\n"
      "table { border-collapse: collapse; margin: 0.5em 0 1.5em; }\n"
      "th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; }\n"
      "th { background: #eef3f8; }\n"
      "td.num { text-align: right; font-variant-numeric: tabular-nums; }\n"
      "figure { margin: 1em 0 2em; } figure img { max-width: 100%; }\n"
      "figcaption { font-style: italic; color: #444; }\n"
      "</style>\n</head>\n<body>\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Kind::kHeading: {
        const std::string tag = "h" + std::to_string(b.level);
        out += "<" + tag + ">" + HtmlEscape(b.text) + "</" + tag + ">\n";
        break;
      }
      case Kind::kParagraph:
        out += "<p>" + HtmlEscape(b.text) + "</p>\n";
        break;
      case Kind::kList:
        out += "<ul>\n";
        for (const auto& item : b.items) out += "<li>" + HtmlEscape(item) + "</li>\n";
        out += "</ul>\n";
        break;
      case Kind::kTable: {
        const Table& t = b.table;
        out += "<table>\n<tr>";
        for (const auto& h : t.header) out += "<th>" + HtmlEscape(h) + "</th>";
        out += "</tr>\n";
        for (const auto& row : t.rows) {
          out += "<tr>";
          for (std::size_t c = 0; c < row.size(); ++c) {
            const bool right = c < t.numeric.size() && t.numeric[c];
            out += (right ? "<td class=\"num\">" : "<td>") + HtmlEscape(row[c]) + "</td>";
          }
          out += "</tr>\n";
        }
        out += "</table>\n";
        break;
      }
      case Kind::kImage: {
        const std::string full = (std::filesystem::path(image_dir) / b.path).string();
        out += "<figure><img alt=\"" + HtmlEscape(b.text) + "\" src=\"data:image/png;base64," +
               Base64Encode(ReadBinary(full)) + "\"><figcaption>" + HtmlEscape(b.text) +
               "</figcaption></figure>\n";
        break;
      }
    }
  }
  out += "</body>\n</html>\n";
  return out;
}

std::string Base64Encode(const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  const std::size_t rest = bytes.size() - i;
  if (rest > 0) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (rest == 2) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += rest == 2 ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace magcal::report
