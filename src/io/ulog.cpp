#include "magcal/io/ulog.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string_view>
#include <vector>

#include "log_detail.h"
#include "magcal/core/text.h"

namespace magcal::io {
namespace {

using detail::Load;
using detail::OffsetError;

constexpr std::uint8_t kMagic[7] = {'U', 'L', 'o', 'g', 0x01, 0x12, 0x35};
constexpr std::size_t kHeaderBytes = 16;
constexpr std::size_t kMessageHeaderBytes = 3;  // uint16 msg_size, uint8 msg_type
constexpr std::uint8_t kSyncMagic[8] = {0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12};
constexpr int kMaxNesting = 8;

enum class Base {
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kInt64,
  kUInt64,
  kFloat,
  kDouble,
  kBool,
  kChar
};

struct BaseInfo {
  std::string_view name;
  Base base;
  std::uint32_t size;
};
constexpr BaseInfo kBases[] = {
    {"int8_t", Base::kInt8, 1},     {"uint8_t", Base::kUInt8, 1},   {"int16_t", Base::kInt16, 2},
    {"uint16_t", Base::kUInt16, 2}, {"int32_t", Base::kInt32, 4},   {"uint32_t", Base::kUInt32, 4},
    {"int64_t", Base::kInt64, 8},   {"uint64_t", Base::kUInt64, 8}, {"float", Base::kFloat, 4},
    {"double", Base::kDouble, 8},   {"bool", Base::kBool, 1},       {"char", Base::kChar, 1}};

const BaseInfo* FindBase(std::string_view type) {
  for (const auto& b : kBases) {
    if (b.name == type) return &b;
  }
  return nullptr;
}

double Decode(Base base, const std::uint8_t* p) {
  switch (base) {
    case Base::kInt8:
      return Load<std::int8_t>(p);
    case Base::kUInt8:
      return Load<std::uint8_t>(p);
    case Base::kInt16:
      return Load<std::int16_t>(p);
    case Base::kUInt16:
      return Load<std::uint16_t>(p);
    case Base::kInt32:
      return Load<std::int32_t>(p);
    case Base::kUInt32:
      return Load<std::uint32_t>(p);
    case Base::kInt64:
      return static_cast<double>(Load<std::int64_t>(p));
    case Base::kUInt64:
      return static_cast<double>(Load<std::uint64_t>(p));
    case Base::kFloat:
      return Load<float>(p);
    case Base::kDouble:
      return Load<double>(p);
    case Base::kBool:
      return p[0] != 0 ? 1.0 : 0.0;
    case Base::kChar:
      return p[0];
  }
  return 0.0;
}

/// "float[3] x" -> type "float", count 3, name "x"; `array` false for a scalar.
struct FieldDef {
  std::string type;
  std::uint32_t count = 1;
  bool array = false;
  std::string name;
};

/// One numeric value in a top-level message.
struct Leaf {
  std::uint32_t offset;
  Base base;
  int column;  // -1: the timestamp
};

/// A topic's message, flattened: where each numeric value is, and its column name.
struct Layout {
  std::vector<Leaf> leaves;
  std::vector<std::string> columns;
  std::uint32_t size = 0;      // bytes, with trailing padding
  std::uint32_t min_size = 0;  // bytes a data message must hold (trailing padding not logged)
  bool has_timestamp = false;
};

struct Subscription {
  std::string topic;
  int instance = 0;
  const Layout* layout = nullptr;
};

// Blanks and the NUL padding of fixed-size fields.
std::string_view Trim(std::string_view s) {
  while (!s.empty() && s.back() == '\0') s.remove_suffix(1);
  return TrimBlanks(s);
}

/// Parses "type name" or "type[n] name" (n may be 0: "char[0] key" is an empty string); nullopt
/// if malformed.
std::optional<FieldDef> ParseField(std::string_view text) {
  text = Trim(text);
  const auto space = text.find(' ');
  if (space == std::string_view::npos || space == 0) return std::nullopt;
  FieldDef f;
  std::string_view type = text.substr(0, space);
  f.name = std::string(Trim(text.substr(space + 1)));
  if (f.name.empty() || f.name.find(' ') != std::string::npos) return std::nullopt;
  const auto bracket = type.find('[');
  if (bracket != std::string_view::npos) {
    if (type.back() != ']') return std::nullopt;
    const std::string_view digits = type.substr(bracket + 1, type.size() - bracket - 2);
    const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), f.count);
    if (r.ec != std::errc() || r.ptr != digits.data() + digits.size() || f.count > 65535) {
      return std::nullopt;
    }
    f.array = true;
    type = type.substr(0, bracket);
  }
  if (type.empty()) return std::nullopt;
  f.type = std::string(type);
  return f;
}

bool IsPadding(const FieldDef& f) { return f.name.rfind("_padding", 0) == 0; }

class ULogParser {
 public:
  ULogParser(std::span<const std::uint8_t> bytes, const std::string& name)
      : bytes_(bytes), name_(name) {}
  FlightLog Parse();

 private:
  void ParseFlags(const std::uint8_t* body, std::size_t size, std::uint64_t at);
  void ParseFormat(const std::uint8_t* body, std::size_t size, std::uint64_t at);
  void ParseKeyValue(char type, const std::uint8_t* body, std::size_t size, std::uint64_t at);
  void ParseSubscription(const std::uint8_t* body, std::size_t size, std::uint64_t at);
  void ParseData(const std::uint8_t* body, std::size_t size, std::uint64_t at);
  void ParseText(char type, const std::uint8_t* body, std::size_t size, std::uint64_t at);
  void ParseMessage(char type, const std::uint8_t* body, std::size_t size, std::uint64_t at);
  const Layout& LayoutOf(const std::string& topic, std::uint64_t at);
  std::uint32_t Expand(const std::string& format, const std::string& prefix, std::uint32_t base,
                       int depth, Layout& out, std::uint64_t at);
  std::uint64_t SegmentEnd(std::uint64_t pos) const;
  [[noreturn]] void Fail(std::uint64_t at, const std::string& message) const {
    throw OffsetError(name_, at, message);
  }

  std::span<const std::uint8_t> bytes_;
  const std::string& name_;
  FlightLog log_;
  detail::SeriesTable table_;
  std::map<std::string, std::vector<FieldDef>> formats_;
  std::map<std::string, Layout> layouts_;
  std::map<std::uint16_t, Subscription> subscriptions_;
  std::vector<std::uint64_t> appended_;  // appended-data offsets, ascending
  std::set<char> unknown_types_;
  bool in_data_ = false;
  std::size_t messages_ = 0;
  std::uint64_t last_time_us_ = 0;  // latest data timestamp so far
  std::size_t leaves_ = 0;          // values per row over all layouts (bounded by the file size)
};

void ULogParser::ParseFlags(const std::uint8_t* body, std::size_t size, std::uint64_t at) {
  if (size < 40) Fail(at, "flag bits message 'B' has " + std::to_string(size) + " bytes, not 40");
  const std::uint8_t* incompat = body + 8;
  if ((incompat[0] & ~0x01u) != 0 ||
      std::any_of(incompat + 1, incompat + 8, [](std::uint8_t b) { return b != 0; })) {
    Fail(at,
         "the log sets incompatible flag bits this reader does not know (a newer ULog "
         "version): it cannot be read safely");
  }
  if ((incompat[0] & 0x01u) == 0) return;
  for (int i = 0; i < 3; ++i) {
    const auto off = Load<std::uint64_t>(body + 16 + 8 * i);
    if (off == 0) continue;
    if (off < kHeaderBytes || off > bytes_.size()) {
      Fail(at, "appended-data offset " + std::to_string(off) + " is outside the file (" +
                   std::to_string(bytes_.size()) + " bytes)");
    }
    appended_.push_back(off);
  }
  std::sort(appended_.begin(), appended_.end());
}

void ULogParser::ParseFormat(const std::uint8_t* body, std::size_t size, std::uint64_t at) {
  const std::string text(reinterpret_cast<const char*>(body), size);
  const auto colon = text.find(':');
  if (colon == std::string::npos || colon == 0) {
    Fail(at, "format message 'F' without \"name:\" (\"" +
                 detail::Printable(body, std::min<std::size_t>(size, 40)) + "\")");
  }
  const std::string fname = text.substr(0, colon);
  std::vector<FieldDef> fields;
  std::string_view rest = std::string_view(text).substr(colon + 1);
  while (!rest.empty()) {
    const auto semi = rest.find(';');
    const std::string_view item = rest.substr(0, semi);
    rest = semi == std::string_view::npos ? std::string_view() : rest.substr(semi + 1);
    if (Trim(item).empty()) continue;
    auto f = ParseField(item);
    if (!f) Fail(at, "format '" + fname + "': malformed field \"" + std::string(item) + "\"");
    fields.push_back(std::move(*f));
  }
  if (fields.empty()) Fail(at, "format '" + fname + "' has no fields");
  formats_[fname] = std::move(fields);  // a layout already built for a subscription is kept
}

std::uint32_t ULogParser::Expand(const std::string& format, const std::string& prefix,
                                 std::uint32_t base, int depth, Layout& out, std::uint64_t at) {
  if (depth > kMaxNesting)
    Fail(at, "format '" + format + "' nests deeper than 8 levels (a cycle?)");
  const auto it = formats_.find(format);
  if (it == formats_.end()) Fail(at, "type '" + format + "' is used but never defined");
  std::uint64_t offset = base;
  for (const FieldDef& f : it->second) {
    const BaseInfo* b = FindBase(f.type);
    for (std::uint32_t i = 0; i < f.count; ++i) {
      const std::string column =
          prefix + f.name + (f.array ? "[" + std::to_string(i) + "]" : std::string());
      if (b != nullptr) {
        if (!IsPadding(f) && b->base != Base::kChar) {
          const bool ts = depth == 0 && f.name == "timestamp" && !f.array;
          out.leaves.push_back({static_cast<std::uint32_t>(offset), b->base,
                                ts ? -1 : static_cast<int>(out.columns.size())});
          if (ts) {
            out.has_timestamp = true;
          } else {
            out.columns.push_back(column);
          }
        }
        offset += b->size;
      } else {
        offset =
            Expand(f.type, column + ".", static_cast<std::uint32_t>(offset), depth + 1, out, at);
      }
      if (offset > 65535) Fail(at, "format '" + format + "' is larger than a message can be");
    }
  }
  return static_cast<std::uint32_t>(offset);
}

const Layout& ULogParser::LayoutOf(const std::string& topic, std::uint64_t at) {
  if (auto it = layouts_.find(topic); it != layouts_.end()) return it->second;
  const auto fit = formats_.find(topic);
  if (fit == formats_.end()) Fail(at, "subscription to '" + topic + "', which has no format");
  Layout layout;
  layout.size = Expand(topic, "", 0, 0, layout, at);
  // Trailing padding of a top-level message is not logged.
  std::uint32_t trailing = 0;
  for (auto f = fit->second.rbegin(); f != fit->second.rend() && IsPadding(*f); ++f) {
    const BaseInfo* b = FindBase(f->type);
    if (b == nullptr) break;
    trailing += b->size * f->count;
  }
  layout.min_size = layout.size - std::min(trailing, layout.size);
  leaves_ += layout.leaves.size();
  if (leaves_ > bytes_.size() + 65536) {
    Fail(at, "the formats subscribed to describe more fields than the file could hold");
  }
  return layouts_[topic] = std::move(layout);
}

void ULogParser::ParseKeyValue(char type, const std::uint8_t* body, std::size_t size,
                               std::uint64_t at) {
  std::size_t skip = (type == 'M' || type == 'Q') ? 1 : 0;  // is_continued / default_types
  if (size < skip + 1) Fail(at, std::string("message '") + type + "' too short");
  const std::uint8_t flags = skip ? body[0] : 0;
  const std::size_t key_len = body[skip];
  if (skip + 1 + key_len > size) Fail(at, std::string("message '") + type + "' key runs past it");
  auto field =
      ParseField(std::string_view(reinterpret_cast<const char*>(body + skip + 1), key_len));
  if (!field) Fail(at, std::string("message '") + type + "': malformed key");
  const std::uint8_t* value = body + skip + 1 + key_len;
  const std::size_t value_len = size - skip - 1 - key_len;
  const BaseInfo* b = FindBase(field->type);
  if (type == 'I' || type == 'M') {
    std::string text;
    if (b != nullptr && b->base == Base::kChar) {
      text = detail::Printable(value, value_len);
    } else if (b != nullptr && !field->array && value_len >= b->size) {
      const double v = Decode(b->base, value);
      text = std::to_string(v);
    }
    std::string& slot = log_.info[field->name];
    slot = (type == 'M' && flags != 0) ? slot + text : text;
    return;
  }
  if (b == nullptr || field->array || b->base == Base::kChar || value_len < b->size) {
    Fail(at, std::string("parameter message '") + type + "' for '" + field->name +
                 "' has an unusable type or value");
  }
  const double v = Decode(b->base, value);
  if (type == 'Q') {
    if (flags & 0x01) log_.default_parameters[field->name] = v;
  } else if (!in_data_) {
    log_.parameters[field->name] = v;
  } else {
    log_.parameter_changes.push_back({last_time_us_, field->name, v});
  }
}

void ULogParser::ParseSubscription(const std::uint8_t* body, std::size_t size, std::uint64_t at) {
  if (size < 4) Fail(at, "subscription message 'A' too short");
  Subscription s;
  s.instance = body[0];
  const auto msg_id = Load<std::uint16_t>(body + 1);
  s.topic = std::string(Trim(std::string_view(reinterpret_cast<const char*>(body + 3), size - 3)));
  s.layout = &LayoutOf(s.topic, at);
  subscriptions_[msg_id] = std::move(s);
}

void ULogParser::ParseData(const std::uint8_t* body, std::size_t size, std::uint64_t at) {
  if (size < 2) Fail(at, "data message 'D' too short");
  const auto msg_id = Load<std::uint16_t>(body);
  const auto it = subscriptions_.find(msg_id);
  if (it == subscriptions_.end()) {
    Fail(at, "data message for msg_id " + std::to_string(msg_id) + ", which has no subscription");
  }
  const Subscription& sub = it->second;
  const Layout& layout = *sub.layout;
  const std::uint8_t* data = body + 2;
  const std::size_t len = size - 2;
  if (len < layout.min_size || len > layout.size) {
    Fail(at, "data message for '" + sub.topic + "' has " + std::to_string(len) +
                 " bytes, its format says " + std::to_string(layout.min_size) +
                 (layout.min_size == layout.size ? "" : ".." + std::to_string(layout.size)));
  }
  LogSeries& s = table_.Get(sub.topic, sub.instance, layout.columns);
  std::uint64_t t = 0;
  for (const Leaf& leaf : layout.leaves) {
    if (leaf.column < 0) {
      t = Load<std::uint64_t>(data + leaf.offset);
    } else {
      s.values[leaf.column].push_back(Decode(leaf.base, data + leaf.offset));
    }
  }
  s.time_us.push_back(t);
  last_time_us_ = std::max(last_time_us_, t);
}

void ULogParser::ParseText(char type, const std::uint8_t* body, std::size_t size,
                           std::uint64_t at) {
  const std::size_t head = type == 'C' ? 11 : 9;
  if (size < head) Fail(at, std::string("logged-string message '") + type + "' too short");
  LogText t;
  const char level = static_cast<char>(body[0]);
  t.level = (level >= '0' && level <= '7') ? level - '0' : body[0];
  t.time_us = Load<std::uint64_t>(body + head - 8);
  t.text = detail::Printable(body + head, size - head);
  log_.messages.push_back(std::move(t));
}

void ULogParser::ParseMessage(char type, const std::uint8_t* body, std::size_t size,
                              std::uint64_t at) {
  if (std::strchr("ARDLCSO", type) != nullptr) in_data_ = true;
  switch (type) {
    case 'B':
      if (messages_ != 0) Fail(at, "flag bits message 'B' is not the first message");
      ParseFlags(body, size, at);
      break;
    case 'F':
      ParseFormat(body, size, at);
      break;
    case 'I':
    case 'M':
    case 'P':
    case 'Q':
      ParseKeyValue(type, body, size, at);
      break;
    case 'A':
      ParseSubscription(body, size, at);
      break;
    case 'R':
      if (size < 2) Fail(at, "unsubscription message 'R' too short");
      subscriptions_.erase(Load<std::uint16_t>(body));
      break;
    case 'D':
      ParseData(body, size, at);
      break;
    case 'L':
    case 'C':
      ParseText(type, body, size, at);
      break;
    case 'S':
      if (size < 8 || std::memcmp(body, kSyncMagic, 8) != 0)
        Fail(at, "sync message 'S' is damaged");
      break;
    case 'O':
      if (size < 2) Fail(at, "dropout message 'O' too short");
      log_.dropouts.push_back({at, Load<std::uint16_t>(body)});
      break;
    default:
      if (type < 'A' || type > 'Z') {
        Fail(at, "not a ULog message (type byte 0x" +
                     std::string(1, "0123456789abcdef"[(type >> 4) & 0xf]) +
                     std::string(1, "0123456789abcdef"[type & 0xf]) + "): the file is corrupt");
      }
      unknown_types_.insert(type);  // a newer message type: skipped, as the format asks
  }
  ++messages_;
}

std::uint64_t ULogParser::SegmentEnd(std::uint64_t pos) const {
  for (std::uint64_t off : appended_) {
    if (off > pos) return off;
  }
  return bytes_.size();
}

FlightLog ULogParser::Parse() {
  log_.format = LogFormat::kULog;
  log_.name = name_;
  if (bytes_.size() < kHeaderBytes || !IsULog(bytes_)) {
    throw OffsetError(name_, 0, "not a ULog file (no \"ULog\" magic and 16-byte header)");
  }
  std::uint64_t pos = kHeaderBytes;
  while (pos < bytes_.size()) {
    const std::uint64_t end = SegmentEnd(pos);
    if (end - pos < kMessageHeaderBytes ||
        end - pos < kMessageHeaderBytes + Load<std::uint16_t>(bytes_.data() + pos)) {
      if (end == bytes_.size()) {
        log_.truncated = true;
        log_.truncated_at = pos;
        log_.warnings.push_back(name_ + ": byte " + std::to_string(pos) +
                                ": the last message is cut (" + std::to_string(end - pos) +
                                " bytes left): the log ends there, as when power is lost");
        break;
      }
      log_.warnings.push_back(name_ + ": byte " + std::to_string(pos) +
                              ": a message cut before the appended data at byte " +
                              std::to_string(end) + " was dropped");
      pos = end;
      continue;
    }
    const auto size = Load<std::uint16_t>(bytes_.data() + pos);
    const char type = static_cast<char>(bytes_[pos + 2]);
    ParseMessage(type, bytes_.data() + pos + kMessageHeaderBytes, size, pos);
    pos += kMessageHeaderBytes + size;
  }
  if (!unknown_types_.empty()) {
    log_.warnings.push_back(name_ + ": skipped messages of unknown type(s) " +
                            std::string(unknown_types_.begin(), unknown_types_.end()));
  }
  table_.Finish(log_);
  return std::move(log_);
}

}  // namespace

bool IsULog(std::span<const std::uint8_t> head) {
  return head.size() >= sizeof(kMagic) && std::memcmp(head.data(), kMagic, sizeof(kMagic)) == 0;
}

FlightLog ParseULog(std::span<const std::uint8_t> bytes, const std::string& name) {
  return ULogParser(bytes, name).Parse();
}

}  // namespace magcal::io
