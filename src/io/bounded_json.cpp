#include "magcal/io/bounded_json.h"

#include <map>
#include <set>
#include <string>
#include <vector>

#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"

namespace magcal::io {
namespace {

struct Position {
  std::size_t line = 1;
  std::size_t column = 1;  // 1-based byte in the line
};

Position PositionOf(std::string_view text, std::size_t offset) {
  Position p;
  if (offset > text.size()) offset = text.size();
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else {
      ++p.column;
    }
  }
  return p;
}

[[noreturn]] void Fail(std::string_view text, std::size_t offset, const std::string& source,
                       const std::string& message) {
  const Position p = PositionOf(text, offset);
  throw InputError(message, source, p.line, std::to_string(p.column));
}

// Refuses nesting deeper than max_depth before the parser builds anything.
void CheckDepth(std::string_view text, const std::string& source, std::size_t max_depth) {
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > max_depth) {
        Fail(text, i, source,
             "JSON nested deeper than the limit of " + std::to_string(max_depth) + " levels");
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

// The DOM builder of nlohmann::json, with the parser's error position kept for the message.
template <class json>
class Builder {
 public:
  explicit Builder(json& result) : dom_(result, false) {}
  bool null() { return dom_.null(); }
  bool boolean(bool v) { return dom_.boolean(v); }
  bool number_integer(typename json::number_integer_t v) { return dom_.number_integer(v); }
  bool number_unsigned(typename json::number_unsigned_t v) { return dom_.number_unsigned(v); }
  bool number_float(typename json::number_float_t v, const std::string& s) {
    return dom_.number_float(v, s);
  }
  bool string(std::string& v) { return dom_.string(v); }
  bool binary(typename json::binary_t& v) { return dom_.binary(v); }
  bool start_object(std::size_t n) {
    keys_.emplace_back();
    return dom_.start_object(n);
  }
  // A key met twice in one object is refused: nlohmann keeps the last, so `"a": 1.03, "a": 500`
  // would read as 500 without a word.
  bool key(std::string& v) {
    const int occurrence = ++occurrences_[v];
    if (!keys_.empty() && !keys_.back().insert(v).second) {
      duplicate = v;
      duplicate_occurrence = occurrence;
      return false;  // stops the parse
    }
    return dom_.key(v);
  }
  bool end_object() {
    if (!keys_.empty()) keys_.pop_back();
    return dom_.end_object();
  }
  bool start_array(std::size_t n) { return dom_.start_array(n); }
  bool end_array() { return dom_.end_array(); }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) {
    error_position = position;
    last = last_token;
    id = ex.id;
    what = ex.what();
    return dom_.parse_error(position, last_token, ex);
  }

  std::size_t error_position = 0;
  std::string last;
  int id = 0;
  std::string what;
  std::string duplicate;         ///< a key met twice in one object ("" = none)
  int duplicate_occurrence = 0;  ///< which appearance of that key in the text it was

 private:
  nlohmann::detail::json_sax_dom_parser<json> dom_;
  std::vector<std::set<std::string>> keys_;  ///< the keys of each open object
  std::map<std::string, int> occurrences_;   ///< appearances of each key so far
};

// nlohmann's message without its "[json.exception...] parse error at line L, column C: " prefix
// and its unbounded "last read: '...'" quote.
template <class B>
std::string Reason(const B& b) {
  if (b.id == 406) return "number overflow (beyond the range of a double): " + Excerpt(b.last);
  std::string w = b.what;
  std::size_t p = w.find("column ");
  if (p != std::string::npos) p = w.find(": ", p);
  if (p != std::string::npos) w = w.substr(p + 2);
  const std::size_t lr = w.find("; last read:");
  if (lr != std::string::npos) w = w.substr(0, lr);
  if (!b.last.empty()) w += "; last read: " + Excerpt(b.last);
  return w;
}

template <class Json>
Json Parse(std::string_view text, const std::string& source, std::size_t max_depth) {
  CheckDepth(text, source, max_depth);
  Json result;
  Builder<Json> b(result);
  if (!Json::sax_parse(text.begin(), text.end(), &b)) {
    if (!b.duplicate.empty()) {
      // The key's n-th appearance in the text (as a quoted key) is the repeated one.
      const std::string quoted = nlohmann::json(b.duplicate).dump();
      std::size_t at = 0, from = 0;
      for (int seen = 0; seen < b.duplicate_occurrence; ++seen) {
        const std::size_t hit = text.find(quoted, from);
        if (hit == std::string_view::npos) break;
        at = hit;
        from = hit + quoted.size();
      }
      Fail(text, at, source,
           "duplicate key " + Excerpt(b.duplicate) +
               " in one JSON object: a reader would keep one of the values without a word; "
               "remove the other");
    }
    // The parser's position is one past the byte it stopped at; a number that overflows is
    // shown where it starts.
    std::size_t at = b.error_position > 0 ? b.error_position - 1 : 0;
    if (b.id == 406 && b.error_position >= b.last.size()) at = b.error_position - b.last.size();
    Fail(text, at, source, "malformed JSON: " + Reason(b));
  }
  return result;
}

}  // namespace

nlohmann::json ParseJsonBounded(std::string_view text, const std::string& source,
                                std::size_t max_depth) {
  return Parse<nlohmann::json>(text, source, max_depth);
}

nlohmann::ordered_json ParseOrderedJsonBounded(std::string_view text, const std::string& source,
                                               std::size_t max_depth) {
  return Parse<nlohmann::ordered_json>(text, source, max_depth);
}

nlohmann::json ReadJsonFileBounded(const std::string& path, const std::string& what) {
  const std::string source = path == "-" ? "<stdin>" : path;
  const std::string text = ReadFileBounded(path, kMaxJsonFileBytes, what);
  if (text.empty()) throw InputError("the " + what + " is empty", source);
  return ParseJsonBounded(text, source);
}

}  // namespace magcal::io
