#include "magcal/io/dataflash.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>
#include <vector>

#include "log_detail.h"

namespace magcal::io {
namespace {

using detail::Load;
using detail::OffsetError;

constexpr std::uint8_t kHead1 = 0xA3;
constexpr std::uint8_t kHead2 = 0x95;
constexpr std::uint8_t kFmtType = 128;
constexpr std::uint32_t kFmtLength =
    89;  // 3 header + type, length, name[4], format[16], labels[64]

/// Bytes a format character occupies; 0 for an unknown character.
std::uint32_t CharSize(char c) {
  switch (c) {
    case 'b':
    case 'B':
    case 'M':
      return 1;
    case 'h':
    case 'H':
    case 'c':
    case 'C':
      return 2;
    case 'i':
    case 'I':
    case 'f':
    case 'e':
    case 'E':
    case 'L':
    case 'n':
      return 4;
    case 'd':
    case 'q':
    case 'Q':
      return 8;
    case 'N':
      return 16;
    case 'a':
    case 'Z':
      return 64;
    default:
      return 0;
  }
}

bool IsText(char c) { return c == 'n' || c == 'N' || c == 'Z'; }

/// The value of a numeric field (scaled types applied). `c` is not a text type nor 'a'.
double DecodeScalar(char c, const std::uint8_t* p) {
  switch (c) {
    case 'b':
      return Load<std::int8_t>(p);
    case 'B':
    case 'M':
      return Load<std::uint8_t>(p);
    case 'h':
      return Load<std::int16_t>(p);
    case 'H':
      return Load<std::uint16_t>(p);
    case 'i':
      return Load<std::int32_t>(p);
    case 'I':
      return Load<std::uint32_t>(p);
    case 'q':
      return static_cast<double>(Load<std::int64_t>(p));
    case 'Q':
      return static_cast<double>(Load<std::uint64_t>(p));
    case 'f':
      return Load<float>(p);
    case 'd':
      return Load<double>(p);
    case 'c':
      return Load<std::int16_t>(p) * 0.01;
    case 'C':
      return Load<std::uint16_t>(p) * 0.01;
    case 'e':
      return Load<std::int32_t>(p) * 0.01;
    case 'E':
      return Load<std::uint32_t>(p) * 0.01;
    case 'L':
      return Load<std::int32_t>(p) * 1e-7;
    default:
      return std::nan("");
  }
}

std::vector<std::string> SplitLabels(const std::string& labels) {
  std::vector<std::string> out;
  std::string cur;
  for (char ch : labels) {
    if (ch == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(ch);
    }
  }
  if (!cur.empty() || !out.empty()) out.push_back(cur);
  return out;
}

struct Field {
  char type;
  std::string label;
  std::uint32_t offset;  // from the start of the message (header included)
  int column = -1;       // first column of this field in the series, -1 if none
};

/// One message type as its FMT describes it.
struct MessageType {
  bool defined = false;
  bool decodable = true;
  std::uint32_t length = 0;  // with the 3-byte header
  std::string name;
  std::string format;
  std::vector<Field> fields;
  int time_field = -1;
  bool time_in_ms = false;
  int instance_field = -1;
  std::vector<std::string> columns;
  std::string unit_ids, mult_ids;  // FMTU, one character per field
  std::size_t decoded = 0;
};

class DataFlashParser {
 public:
  DataFlashParser(std::span<const std::uint8_t> bytes, const std::string& name)
      : bytes_(bytes), name_(name) {}
  FlightLog Parse();

 private:
  void DefineType(const std::uint8_t* msg, std::uint64_t at);
  void Decode(MessageType& type, const std::uint8_t* msg, std::uint64_t at);
  void DecodeSpecial(const MessageType& type, const std::uint8_t* msg, std::uint64_t time_us);
  std::string Text(const MessageType& type, const std::uint8_t* msg, std::string_view label) const;
  std::optional<double> Number(const MessageType& type, const std::uint8_t* msg,
                               std::string_view label) const;
  void ResolveUnits();
  bool RestIsFill(std::uint64_t pos) const;
  [[noreturn]] void Fail(std::uint64_t at, const std::string& message) const {
    throw OffsetError(name_, at, message);
  }

  std::span<const std::uint8_t> bytes_;
  const std::string& name_;
  FlightLog log_;
  detail::SeriesTable table_;
  std::array<MessageType, 256> types_{};
  std::map<char, std::string> unit_labels_;
  std::map<char, double> multipliers_;
  std::uint64_t last_time_us_ = 0;
};

void DataFlashParser::DefineType(const std::uint8_t* msg, std::uint64_t at) {
  MessageType t;
  t.defined = true;
  const std::uint8_t id = msg[3];
  t.length = msg[4];
  t.name = detail::Printable(msg + 5, 4);
  t.format = detail::Printable(msg + 9, 16);
  const std::vector<std::string> labels = SplitLabels(detail::Printable(msg + 25, 64));
  if (t.name.empty()) Fail(at, "FMT for type " + std::to_string(id) + " has no name");
  if (labels.size() != t.format.size()) {
    Fail(at, "FMT for " + t.name + ": " + std::to_string(t.format.size()) +
                 " format characters (\"" + t.format + "\") but " + std::to_string(labels.size()) +
                 " labels");
  }
  std::uint32_t offset = 3;
  for (std::size_t i = 0; i < t.format.size(); ++i) {
    const std::uint32_t size = CharSize(t.format[i]);
    if (size == 0) t.decodable = false;
    t.fields.push_back({t.format[i], labels[i], offset});
    offset += size;
  }
  if (t.decodable && offset != t.length) {
    Fail(at, "FMT for " + t.name + " says " + std::to_string(t.length) + " bytes, its format \"" +
                 t.format + "\" needs " + std::to_string(offset));
  }
  if (t.length < 3) Fail(at, "FMT for " + t.name + " gives a length under 3 bytes");
  if (!t.decodable) {
    log_.warnings.push_back(name_ + ": message " + t.name +
                            " uses format characters this reader "
                            "does not know (\"" +
                            t.format + "\"): skipped");
  }
  for (std::size_t i = 0; i < t.fields.size(); ++i) {
    Field& f = t.fields[i];
    if (f.label == "TimeUS" || f.label == "TimeMS") {
      t.time_field = static_cast<int>(i);
      t.time_in_ms = f.label == "TimeMS";
    } else if (f.label == "I" &&
               std::string_view("bBhHiI").find(f.type) != std::string_view::npos) {
      t.instance_field = static_cast<int>(i);
    } else if (!IsText(f.type)) {
      f.column = static_cast<int>(t.columns.size());
      if (f.type == 'a') {
        for (int k = 0; k < 32; ++k) t.columns.push_back(f.label + "[" + std::to_string(k) + "]");
      } else {
        t.columns.push_back(f.label);
      }
    }
  }
  // Messages are series by name: a second type of the same name must have the same columns (a
  // log whose FMTs disagree is corrupt; reading it would mix the two layouts).
  for (std::size_t other = 0; other < types_.size(); ++other) {
    const MessageType& o = types_[other];
    if (other != id && o.defined && o.name == t.name && o.columns != t.columns) {
      Fail(at, "FMT defines message " + t.name + " twice with different columns (types " +
                   std::to_string(other) + " \"" + o.format + "\" and " + std::to_string(id) +
                   " \"" + t.format + "\"): the log is corrupt");
    }
  }
  MessageType& slot = types_[id];
  if (slot.defined && (slot.format != t.format || slot.name != t.name || slot.length != t.length)) {
    Fail(at, "FMT redefines type " + std::to_string(id) + " (" + slot.name + " \"" + slot.format +
                 "\" -> " + t.name + " \"" + t.format + "\")");
  }
  if (!slot.defined) slot = std::move(t);
}

std::string DataFlashParser::Text(const MessageType& type, const std::uint8_t* msg,
                                  std::string_view label) const {
  for (const Field& f : type.fields) {
    if (f.label == label && IsText(f.type))
      return detail::Printable(msg + f.offset, CharSize(f.type));
  }
  return {};
}

std::optional<double> DataFlashParser::Number(const MessageType& type, const std::uint8_t* msg,
                                              std::string_view label) const {
  for (const Field& f : type.fields) {
    if (f.label == label && !IsText(f.type) && f.type != 'a')
      return DecodeScalar(f.type, msg + f.offset);
  }
  return std::nullopt;
}

/// FMT-like bookkeeping messages: FMTU, UNIT, MULT, PARM, MSG. Not series.
void DataFlashParser::DecodeSpecial(const MessageType& type, const std::uint8_t* msg,
                                    std::uint64_t time_us) {
  if (type.name == "FMTU") {
    const auto id = Number(type, msg, "FmtType");
    if (!id || !(*id >= 0 && *id <= 255)) return;  // NaN too
    MessageType& target = types_[static_cast<int>(*id)];
    target.unit_ids = Text(type, msg, "UnitIds");
    target.mult_ids = Text(type, msg, "MultIds");
    for (std::size_t i = 0; i < target.unit_ids.size() && i < target.fields.size(); ++i) {
      if (target.unit_ids[i] == '#' && target.instance_field < 0 && target.decoded == 0 &&
          target.fields[i].column >= 0 && target.fields[i].type != 'a') {
        target.instance_field = static_cast<int>(i);  // (its column stays, unused)
      }
    }
  } else if (type.name == "UNIT") {
    const auto id = Number(type, msg, "Id");
    if (id && *id >= 0 && *id <= 255) {  // a char id; NaN and inf are not
      unit_labels_[static_cast<char>(static_cast<unsigned char>(*id))] = Text(type, msg, "Label");
    }
  } else if (type.name == "MULT") {
    const auto id = Number(type, msg, "Id");
    const auto mult = Number(type, msg, "Mult");
    if (id && mult && *id >= 0 && *id <= 255) {
      multipliers_[static_cast<char>(static_cast<unsigned char>(*id))] = *mult;
    }
  } else if (type.name == "PARM") {
    const std::string pname = Text(type, msg, "Name");
    const auto value = Number(type, msg, "Value");
    if (pname.empty() || !value) return;
    const auto [it, fresh] = log_.parameters.try_emplace(pname, *value);
    if (!fresh && it->second != *value) log_.parameter_changes.push_back({time_us, pname, *value});
  } else if (type.name == "MSG") {
    LogText t;
    t.time_us = time_us;
    t.level = 6;
    t.text = Text(type, msg, "Message");
    log_.messages.push_back(std::move(t));
  }
}

void DataFlashParser::Decode(MessageType& type, const std::uint8_t* msg, std::uint64_t at) {
  (void)at;
  std::uint64_t time_us = last_time_us_;
  if (type.time_field >= 0) {
    const Field& f = type.fields[type.time_field];
    const double v = DecodeScalar(f.type, msg + f.offset);
    if (v >= 0 && v < 1.8e19) {
      time_us = type.time_in_ms ? static_cast<std::uint64_t>(v) * 1000
                                : (f.type == 'Q' ? Load<std::uint64_t>(msg + f.offset)
                                                 : static_cast<std::uint64_t>(v));
    }
    last_time_us_ = std::max(last_time_us_, time_us);
  }
  ++type.decoded;
  static const std::string_view kSpecial[] = {"FMTU", "UNIT", "MULT", "PARM", "MSG"};
  if (std::find(std::begin(kSpecial), std::end(kSpecial), type.name) != std::end(kSpecial)) {
    DecodeSpecial(type, msg, time_us);
    return;
  }
  int instance = 0;
  if (type.instance_field >= 0) {
    const Field& f = type.fields[type.instance_field];
    const double v = DecodeScalar(f.type, msg + f.offset);
    instance = (v >= 0 && v <= 65535) ? static_cast<int>(v) : -1;  // (a uint32 I can be huge)
  }
  LogSeries& s = table_.Get(type.name, instance, type.columns);
  s.time_us.push_back(time_us);
  for (std::size_t i = 0; i < type.fields.size(); ++i) {
    const Field& f = type.fields[i];
    if (f.column < 0) continue;
    if (f.type == 'a') {
      for (int k = 0; k < 32; ++k) {
        s.values[f.column + k].push_back(Load<std::int16_t>(msg + f.offset + 2 * k));
      }
    } else {
      s.values[f.column].push_back(DecodeScalar(f.type, msg + f.offset));
    }
  }
}

/// Units per column from FMTU (unit label, and the multiplier of the stored value where the
/// format character does not already scale it).
void DataFlashParser::ResolveUnits() {
  for (LogSeries& s : log_.series) {
    const MessageType* type = nullptr;
    for (const auto& t : types_) {
      if (t.defined && t.name == s.name) type = &t;
    }
    if (type == nullptr || type->unit_ids.empty()) continue;
    for (std::size_t i = 0; i < type->fields.size(); ++i) {
      const Field& f = type->fields[i];
      if (f.column < 0 || i >= type->unit_ids.size()) continue;
      const auto u = unit_labels_.find(type->unit_ids[i]);
      std::string unit = u == unit_labels_.end() ? std::string() : u->second;
      const bool scaled = std::string_view("cCeEL").find(f.type) != std::string_view::npos;
      if (!scaled && i < type->mult_ids.size()) {
        const auto m = multipliers_.find(type->mult_ids[i]);
        if (m != multipliers_.end() && m->second != 1.0 && m->second != 0.0) {
          std::ostringstream os;
          os << unit << " x " << m->second;
          unit = os.str();
        }
      }
      const int n = f.type == 'a' ? 32 : 1;
      for (int k = 0; k < n; ++k) s.units[f.column + k] = unit;
    }
  }
}

bool DataFlashParser::RestIsFill(std::uint64_t pos) const {
  const std::uint8_t fill = bytes_[pos];
  if (fill != 0x00 && fill != 0xFF) return false;
  return std::all_of(bytes_.begin() + static_cast<std::ptrdiff_t>(pos), bytes_.end(),
                     [fill](std::uint8_t b) { return b == fill; });
}

FlightLog DataFlashParser::Parse() {
  log_.format = LogFormat::kDataFlash;
  log_.name = name_;
  if (!IsDataFlash(bytes_)) {
    throw OffsetError(name_, 0, "not a DataFlash log (no 0xA3 0x95 header and FMT message)");
  }
  std::uint64_t pos = 0;
  const std::uint64_t size = bytes_.size();
  while (pos < size) {
    if (size - pos < 3) {
      if (bytes_[pos] != kHead1 || (size - pos == 2 && bytes_[pos + 1] != kHead2)) {
        if (!RestIsFill(pos)) Fail(pos, "expected a message header 0xA3 0x95");
        break;
      }
      log_.truncated = true;
      log_.truncated_at = pos;
      break;
    }
    if (bytes_[pos] != kHead1 || bytes_[pos + 1] != kHead2) {
      if (RestIsFill(pos)) {
        log_.warnings.push_back(name_ + ": byte " + std::to_string(pos) + ": " +
                                std::to_string(size - pos) + " bytes of fill at the end ignored");
        break;
      }
      Fail(pos, "expected a message header 0xA3 0x95: the file is corrupt");
    }
    const std::uint8_t id = bytes_[pos + 2];
    MessageType& type = types_[id];
    const std::uint32_t length = id == kFmtType ? kFmtLength : type.length;
    if (id != kFmtType && !type.defined) {
      Fail(pos,
           "message type " + std::to_string(id) + " has no FMT before it: the file is corrupt");
    }
    if (size - pos < length) {
      log_.truncated = true;
      log_.truncated_at = pos;
      break;
    }
    const std::uint8_t* msg = bytes_.data() + pos;
    if (id == kFmtType) {
      DefineType(msg, pos);
    } else if (type.decodable) {
      Decode(type, msg, pos);
    }
    pos += length;
  }
  if (log_.truncated) {
    log_.warnings.push_back(name_ + ": byte " + std::to_string(log_.truncated_at) +
                            ": the last message is cut: the log ends there, as when power is lost");
  }
  table_.Finish(log_);
  ResolveUnits();
  return std::move(log_);
}

}  // namespace

bool IsDataFlash(std::span<const std::uint8_t> head) {
  return head.size() >= 3 && head[0] == kHead1 && head[1] == kHead2 && head[2] == kFmtType;
}

FlightLog ParseDataFlash(std::span<const std::uint8_t> bytes, const std::string& name) {
  return DataFlashParser(bytes, name).Parse();
}

}  // namespace magcal::io
