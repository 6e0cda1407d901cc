#pragma once
// A small document model (headings, paragraphs, bullet lists, tables, images) rendered to
// Markdown and to a self-contained HTML page, so both summaries carry the very same text and
// numbers.

#include <string>
#include <vector>

namespace magcal::report {

/// A table of already formatted cells; `numeric[c]` right-aligns column c.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  ///< each row has header.size() cells
  std::vector<bool> numeric;                   ///< empty: every column left-aligned
};

/// Thread-safety: a Document is built by one thread; distinct objects are independent.
class Document {
 public:
  /// Heading of level 1..3.
  Document& Heading(int level, std::string text);
  Document& Paragraph(std::string text);
  Document& List(std::vector<std::string> items);
  /// Throws InputError if a row's size differs from the header's.
  Document& AddTable(Table table);
  /// An image file, `path` relative to the document's directory, with its caption.
  Document& Image(std::string path, std::string caption);

  /// GitHub-flavoured Markdown (pipe tables; '|' in cells escaped).
  std::string ToMarkdown() const;
  /// One HTML5 page; PNG images are embedded as data: URIs read from `image_dir` / path, so the
  /// page is a single file. Throws InputError naming an image that cannot be read.
  std::string ToHtml(const std::string& title, const std::string& image_dir) const;

 private:
  enum class Kind { kHeading, kParagraph, kList, kTable, kImage };
  struct Block {
    Kind kind = Kind::kParagraph;
    int level = 1;
    std::string text;  // heading, paragraph, image caption
    std::string path;  // image
    std::vector<std::string> items;
    Table table;
  };
  std::vector<Block> blocks_;
};

/// Base64 (RFC 4648, with padding) of a byte string.
std::string Base64Encode(const std::string& bytes);
/// HTML text escaping of &, <, >, " and '.
std::string HtmlEscape(const std::string& text);

}  // namespace magcal::report
