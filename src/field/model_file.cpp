#include "magcal/field/model_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include "magcal/core/bounded_input.h"
#include "magcal/core/error.h"

namespace magcal::field {
namespace {

constexpr double kStandardRadius_km = 6371.2;  // IGRF and WMM reference radius

struct Token {
  std::string_view text;
  int field;  // 1-based
};

struct Line {
  std::string_view text;
  std::size_t number;  // 1-based
  std::vector<Token> tokens;
};

// Splits into lines of whitespace-separated tokens, leaving out blank lines. Refuses text beyond
// the model-file limits (size, line length) first.
std::vector<Line> SplitLines(std::string_view text, const std::string& source) {
  if (text.size() > kMaxModelFileBytes) {
    throw InputError("the coefficient file is larger than the limit of " +
                         ByteSize(kMaxModelFileBytes),
                     source);
  }
  CheckLineLengths(text, kMaxTextLineBytes, source);
  std::vector<Line> lines;
  std::size_t start = 0, number = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    ++number;
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    Line l{line, number, {}};
    std::size_t i = 0;
    int field = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && line[j] != ' ' && line[j] != '\t') ++j;
      l.tokens.push_back({line.substr(i, j - i), ++field});
      i = j;
    }
    if (!l.tokens.empty()) lines.push_back(std::move(l));
    if (end == text.size()) break;
    start = end + 1;
  }
  return lines;
}

// The number of the last non-blank line (1 for an empty text).
std::size_t EndLine(const std::vector<Line>& lines) { return lines.empty() ? 1 : lines.back().number; }

bool IsComment(const Line& l) { return !l.tokens.empty() && l.tokens[0].text.front() == '#'; }
bool IsBlank(const Line& l) { return l.tokens.empty(); }

bool IsDigitChar(char c) { return c >= '0' && c <= '9'; }
char LowerChar(char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; }
bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (LowerChar(a[i]) != LowerChar(b[i])) return false;
  }
  return true;
}

// "14th Generation" anywhere in a comment line (any case) -> "14"; empty if absent. The number
// is limited to 9 digits.
std::string GenerationNumber(std::string_view t) {
  constexpr std::string_view kWord = "generation";
  for (std::size_t p = 0; p + kWord.size() <= t.size(); ++p) {
    if (!EqualsIgnoreCase(t.substr(p, kWord.size()), kWord) || p < 4 || t[p - 1] != ' ') continue;
    const std::string_view suffix = t.substr(p - 3, 2);
    if (!EqualsIgnoreCase(suffix, "st") && !EqualsIgnoreCase(suffix, "nd") &&
        !EqualsIgnoreCase(suffix, "rd") && !EqualsIgnoreCase(suffix, "th")) {
      continue;
    }
    std::size_t b = p - 3;
    while (b > 0 && IsDigitChar(t[b - 1])) --b;
    if (b == p - 3 || p - 3 - b > 9) continue;
    return std::string(t.substr(b, p - 3 - b));
  }
  return {};
}

// A comment line "# IGRF 14" (any case, any spacing) -> "14"; empty otherwise.
std::string IgrfNameNumber(std::string_view t) {
  std::size_t i = 0;
  auto skip_space = [&] {
    const std::size_t from = i;
    while (i < t.size() && (t[i] == ' ' || t[i] == '\t')) ++i;
    return i > from;
  };
  if (t.empty() || t[0] != '#') return {};
  ++i;
  skip_space();
  if (!EqualsIgnoreCase(t.substr(i, 4), "igrf")) return {};
  i += 4;
  if (!skip_space()) return {};
  const std::size_t b = i;
  while (i < t.size() && IsDigitChar(t[i])) ++i;
  if (i == b || i - b > 9) return {};
  const std::string number(t.substr(b, i - b));
  skip_space();
  return i == t.size() ? number : std::string();
}

// The secular-variation column label "YYYY[.0*]-YY[YY]" -> {from, to as written, digits of to}.
bool ParseSvRange(std::string_view t, int* from, int* to, int* to_digits) {
  std::size_t i = 0;
  while (i < t.size() && i < 4 && IsDigitChar(t[i])) ++i;
  if (i != 4) return false;
  *from = std::stoi(std::string(t.substr(0, 4)));
  if (i < t.size() && t[i] == '.') {
    ++i;
    while (i < t.size() && t[i] == '0') ++i;
  }
  if (i >= t.size() || t[i] != '-') return false;
  ++i;
  const std::size_t b = i;
  while (i < t.size() && IsDigitChar(t[i])) ++i;
  if (i != t.size() || i - b < 2 || i - b > 4) return false;
  *to = std::stoi(std::string(t.substr(b)));
  *to_digits = static_cast<int>(i - b);
  return true;
}

[[noreturn]] void Fail(const std::string& source, const Line& l, const std::string& message,
                       int field = 0) {
  throw InputError(message, source, l.number, field > 0 ? std::to_string(field) : std::string());
}

double ParseDouble(const std::string& source, const Line& l, const Token& t, const char* what) {
  double v = 0.0;
  const char* first = t.text.data();
  const char* last = first + t.text.size();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last || !std::isfinite(v)) {
    Fail(source, l,
         std::string("expected a number (") + what + "), found " + Excerpt(t.text),
         t.field);
  }
  return v;
}

int ParseInt(const std::string& source, const Line& l, const Token& t, const char* what) {
  int v = 0;
  const char* first = t.text.data();
  const char* last = first + t.text.size();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || ptr != last) {
    Fail(source, l,
         std::string("expected an integer (") + what + "), found " + Excerpt(t.text),
         t.field);
  }
  return v;
}

// Keeps track of which coefficients of a file were given, to refuse duplicates and gaps.
class CoverageChecker {
 public:
  explicit CoverageChecker(std::string source) : source_(std::move(source)) {}
  void Add(const Line& l, int n, int m, bool is_h, int field_n) {
    if (n < 1 || n > kMaxDegree) {
      Fail(source_, l,
           "degree n = " + std::to_string(n) + " outside 1.." + std::to_string(kMaxDegree),
           field_n);
    }
    if (m < 0 || m > n) {
      Fail(source_, l, "order m = " + std::to_string(m) + " outside 0..n = " + std::to_string(n),
           field_n + 1);
    }
    if (is_h && m == 0) Fail(source_, l, "h_n^0 does not exist (m = 0)", field_n + 1);
    if (!seen_.insert({n, m, is_h}).second) {
      Fail(source_, l,
           std::string("duplicate coefficient ") + (is_h ? "h" : "g") + "(" + std::to_string(n) +
               "," + std::to_string(m) + ")");
    }
    max_n_ = std::max(max_n_, n);
    min_n_ = std::min(min_n_, n);
  }
  int max_degree() const { return max_n_; }
  // Every g(n,m), h(n,m>0) for min_degree <= n <= max_degree must be present.
  void RequireComplete(const Line& last, int min_degree) const {
    if (max_n_ == 0) Fail(source_, last, "no coefficients found");
    for (int n = min_degree; n <= max_n_; ++n) {
      for (int m = 0; m <= n; ++m) {
        for (bool is_h : {false, true}) {
          if (is_h && m == 0) continue;
          if (!seen_.count({n, m, is_h})) {
            Fail(source_, last,
                 std::string("coefficient ") + (is_h ? "h" : "g") + "(" + std::to_string(n) + "," +
                     std::to_string(m) + ") is missing (the file ends at line " +
                     std::to_string(last.number) + ")");
          }
        }
      }
    }
  }

 private:
  std::string source_;
  std::set<std::tuple<int, int, bool>> seen_;
  int max_n_ = 0;
  int min_n_ = kMaxDegree + 1;
};

void Finish(ModelData& d) {
  for (auto& e : d.epochs) e.TrimToEffectiveDegree();
  d.secular_variation.TrimToEffectiveDegree();
}

}  // namespace

ModelData ParseIgrfText(std::string_view text, const std::string& source) {
  const std::vector<Line> lines = SplitLines(text, source);
  ModelData d;
  d.reference_radius_km = kStandardRadius_km;
  std::size_t i = 0;
  for (; i < lines.size() && (IsComment(lines[i]) || IsBlank(lines[i])); ++i) {
    if (d.name.empty()) {
      const std::string g = GenerationNumber(lines[i].text);
      if (!g.empty()) d.name = "IGRF-" + g;
    }
  }
  if (d.name.empty()) d.name = "IGRF (" + source + ")";
  if (i >= lines.size() || lines[i].tokens.empty() || lines[i].tokens[0].text != "c/s") {
    throw InputError("not an IGRF coefficient file: expected the 'c/s deg ord ...' header line",
                     source, i < lines.size() ? lines[i].number : EndLine(lines));
  }
  ++i;
  if (i >= lines.size() || lines[i].tokens.size() < 5 || lines[i].tokens[0].text != "g/h" ||
      lines[i].tokens[1].text != "n" || lines[i].tokens[2].text != "m") {
    throw InputError("expected the 'g/h n m YEAR ... SV' header line", source,
                     i < lines.size() ? lines[i].number : EndLine(lines));
  }
  const Line& header = lines[i];
  const std::size_t ncols = header.tokens.size() - 3;  // epochs + SV column
  for (std::size_t k = 3; k + 1 < header.tokens.size(); ++k) {
    const double year = ParseDouble(source, header, header.tokens[k], "epoch year");
    if (!d.epochs_year.empty() && !(year > d.epochs_year.back())) {
      Fail(source, header, "epochs must increase", header.tokens[k].field);
    }
    d.epochs_year.push_back(year);
  }
  // The last column is the secular variation, labelled "YYYY-YY" (its validity).
  const Token& sv_label = header.tokens.back();
  int sv_from = 0, sv_to = 0, sv_to_digits = 0;
  if (!ParseSvRange(sv_label.text, &sv_from, &sv_to, &sv_to_digits)) {
    Fail(source, header,
         "the last column must be the secular variation labelled 'YYYY-YY', found " +
             Excerpt(sv_label.text),
         sv_label.field);
  }
  if (sv_to_digits == 2) sv_to += sv_from / 100 * 100 + (sv_to < sv_from % 100 ? 100 : 0);
  if (std::abs(sv_from - d.epochs_year.back()) > 1e-9 || sv_to <= sv_from) {
    Fail(source, header,
         "the secular-variation column " + Excerpt(sv_label.text) +
             " must start at the last epoch",
         sv_label.field);
  }
  d.valid_from_year = d.epochs_year.front();
  d.valid_to_year = sv_to;
  d.epochs.assign(d.epochs_year.size(), GaussCoefficients::Zero(kMaxDegree));
  d.secular_variation = GaussCoefficients::Zero(kMaxDegree);

  CoverageChecker coverage(source);
  const Line* last = &header;
  for (++i; i < lines.size(); ++i) {
    const Line& l = lines[i];
    if (IsBlank(l) || IsComment(l)) continue;
    last = &l;
    if (l.tokens.size() != 3 + ncols) {
      Fail(source, l,
           "expected " + std::to_string(3 + ncols) + " fields (g/h, n, m, " +
               std::to_string(ncols - 1) + " epochs, SV), found " +
               std::to_string(l.tokens.size()));
    }
    const std::string_view gh = l.tokens[0].text;
    if (gh != "g" && gh != "h") Fail(source, l, "expected 'g' or 'h'", 1);
    const bool is_h = gh == "h";
    const int n = ParseInt(source, l, l.tokens[1], "degree n");
    const int m = ParseInt(source, l, l.tokens[2], "order m");
    coverage.Add(l, n, m, is_h, 2);
    const int k = PackedIndex(n, m);
    for (std::size_t e = 0; e < d.epochs.size(); ++e) {
      const double v = ParseDouble(source, l, l.tokens[3 + e], "coefficient (nT)");
      (is_h ? d.epochs[e].h : d.epochs[e].g)[k] = v;
    }
    const double sv = ParseDouble(source, l, l.tokens.back(), "secular variation (nT/yr)");
    (is_h ? d.secular_variation.h : d.secular_variation.g)[k] = sv;
  }
  coverage.RequireComplete(*last, 1);
  Finish(d);
  return d;
}

ModelData ParseShc(std::string_view text, const std::string& source) {
  const std::vector<Line> lines = SplitLines(text, source);
  ModelData d;
  d.reference_radius_km = kStandardRadius_km;
  std::size_t i = 0;
  for (; i < lines.size() && (IsComment(lines[i]) || IsBlank(lines[i])); ++i) {
    if (d.name.empty()) {
      const std::string g = IgrfNameNumber(lines[i].text);
      if (!g.empty()) d.name = "IGRF-" + g;
    }
  }
  if (d.name.empty()) d.name = "SHC (" + source + ")";
  if (i >= lines.size()) throw InputError("not an SHC file: no parameter line", source);
  const Line& params = lines[i];
  if (params.tokens.size() != 5 && params.tokens.size() != 7) {
    Fail(source, params,
         "expected the SHC parameter line 'N_min N_max N_times spline_order N_step [t_start "
         "t_end]'");
  }
  const int nmin = ParseInt(source, params, params.tokens[0], "N_min");
  const int nmax = ParseInt(source, params, params.tokens[1], "N_max");
  const int ntimes = ParseInt(source, params, params.tokens[2], "N_times");
  const int order = ParseInt(source, params, params.tokens[3], "spline order");
  ParseInt(source, params, params.tokens[4], "N_step");
  if (nmin < 1 || nmax < nmin || nmax > kMaxDegree) {
    Fail(source, params,
         "degrees " + std::to_string(nmin) + ".." + std::to_string(nmax) + " not within 1.." +
             std::to_string(kMaxDegree));
  }
  if (ntimes < 1) Fail(source, params, "N_times must be >= 1", 3);
  if (!((order == 2 && ntimes >= 2) || (order == 1 && ntimes == 1))) {
    Fail(source, params,
         "only piecewise-linear (spline order 2) or single-epoch (order 1) models are supported",
         4);
  }
  ++i;
  while (i < lines.size() && (IsComment(lines[i]) || IsBlank(lines[i]))) ++i;
  if (i >= lines.size()) throw InputError("SHC file ends before the line of times", source);
  const Line& times = lines[i];
  if (times.tokens.size() != std::size_t(ntimes)) {
    Fail(source, times,
         "expected " + std::to_string(ntimes) + " times, found " +
             std::to_string(times.tokens.size()));
  }
  for (const Token& t : times.tokens) {
    const double year = ParseDouble(source, times, t, "time (decimal year)");
    if (!d.epochs_year.empty() && !(year > d.epochs_year.back())) {
      Fail(source, times, "times must increase", t.field);
    }
    d.epochs_year.push_back(year);
  }
  if (params.tokens.size() == 7) {
    d.valid_from_year = ParseDouble(source, params, params.tokens[5], "t_start");
    d.valid_to_year = ParseDouble(source, params, params.tokens[6], "t_end");
    if (!(d.valid_to_year >= d.valid_from_year)) Fail(source, params, "t_end < t_start", 7);
  } else {
    d.valid_from_year = d.epochs_year.front();
    d.valid_to_year = d.epochs_year.back();
  }
  d.epochs.assign(d.epochs_year.size(), GaussCoefficients::Zero(kMaxDegree));
  d.secular_variation = GaussCoefficients::Zero(0);
  CoverageChecker coverage(source);
  const Line* last = &times;
  for (++i; i < lines.size(); ++i) {
    const Line& l = lines[i];
    if (IsBlank(l) || IsComment(l)) continue;
    last = &l;
    if (l.tokens.size() != std::size_t(2 + ntimes)) {
      Fail(source, l,
           "expected " + std::to_string(2 + ntimes) + " fields (n, m, " + std::to_string(ntimes) +
               " values), found " + std::to_string(l.tokens.size()));
    }
    const int n = ParseInt(source, l, l.tokens[0], "degree n");
    const int ms = ParseInt(source, l, l.tokens[1], "order m");
    if (n < nmin || n > nmax) {
      Fail(source, l,
           "degree " + std::to_string(n) + " outside the declared " + std::to_string(nmin) + ".." +
               std::to_string(nmax),
           1);
    }
    const bool is_h = ms < 0;
    const int m = is_h ? -ms : ms;
    coverage.Add(l, n, m, is_h, 1);
    const int k = PackedIndex(n, m);
    for (int e = 0; e < ntimes; ++e) {
      const double v = ParseDouble(source, l, l.tokens[2 + e], "coefficient (nT)");
      (is_h ? d.epochs[e].h : d.epochs[e].g)[k] = v;
    }
  }
  coverage.RequireComplete(*last, nmin);
  if (coverage.max_degree() != nmax) {
    Fail(source, *last,
         "the header declares N_max = " + std::to_string(nmax) + " but the file stops at " +
             std::to_string(coverage.max_degree()));
  }
  Finish(d);
  return d;
}

ModelData ParseWmmCof(std::string_view text, const std::string& source) {
  const std::vector<Line> lines = SplitLines(text, source);
  ModelData d;
  d.reference_radius_km = kStandardRadius_km;
  std::size_t i = 0;
  while (i < lines.size() && IsBlank(lines[i])) ++i;
  if (i >= lines.size() || lines[i].tokens.size() < 2) {
    throw InputError("not a WMM coefficient file: expected the 'EPOCH NAME DATE' line", source,
                     i < lines.size() ? lines[i].number : 1);
  }
  const Line& header = lines[i];
  const double epoch = ParseDouble(source, header, header.tokens[0], "epoch (decimal year)");
  d.name = std::string(header.tokens[1].text);
  d.epochs_year = {epoch};
  d.valid_from_year = epoch;
  d.valid_to_year = epoch + 5.0;  // the WMM is issued for five years
  d.epochs.assign(1, GaussCoefficients::Zero(kMaxDegree));
  d.secular_variation = GaussCoefficients::Zero(kMaxDegree);
  CoverageChecker coverage(source);
  const Line* last = &header;
  bool terminated = false;
  for (++i; i < lines.size(); ++i) {
    const Line& l = lines[i];
    if (IsBlank(l)) continue;
    last = &l;
    if (l.tokens[0].text.substr(0, 4) == "9999") {
      terminated = true;
      break;
    }
    if (l.tokens.size() != 6) {
      Fail(source, l,
           "expected 6 fields (n m g h gdot hdot), found " + std::to_string(l.tokens.size()));
    }
    const int n = ParseInt(source, l, l.tokens[0], "degree n");
    const int m = ParseInt(source, l, l.tokens[1], "order m");
    coverage.Add(l, n, m, false, 1);
    if (m > 0) coverage.Add(l, n, m, true, 1);
    const int k = PackedIndex(n, m);
    d.epochs[0].g[k] = ParseDouble(source, l, l.tokens[2], "g (nT)");
    d.epochs[0].h[k] = ParseDouble(source, l, l.tokens[3], "h (nT)");
    d.secular_variation.g[k] = ParseDouble(source, l, l.tokens[4], "gdot (nT/yr)");
    d.secular_variation.h[k] = ParseDouble(source, l, l.tokens[5], "hdot (nT/yr)");
    if (m == 0 && (d.epochs[0].h[k] != 0.0 || d.secular_variation.h[k] != 0.0)) {
      Fail(source, l, "h_n^0 must be 0", 4);
    }
  }
  if (!terminated) {
    Fail(source, *last, "the coefficient list must end with a line of 9s (truncated file?)");
  }
  coverage.RequireComplete(*last, 1);
  Finish(d);
  return d;
}

ModelFileFormat DetectFormat(std::string_view text, const std::string& source) {
  const std::vector<Line> lines = SplitLines(text, source);
  for (const Line& l : lines) {
    if (IsBlank(l) || IsComment(l)) continue;
    if (l.tokens[0].text == "c/s" || l.tokens[0].text == "g/h") return ModelFileFormat::kIgrfText;
    // WMM: "2025.0 WMM-2025 11/13/2024"; SHC: all-integer parameter line.
    if (l.tokens.size() >= 2 && l.tokens[0].text.find('.') != std::string_view::npos) {
      return ModelFileFormat::kWmmCof;
    }
    if (l.tokens.size() == 5 || l.tokens.size() == 7) return ModelFileFormat::kShc;
    throw InputError("cannot tell the coefficient file's format (IGRF text, SHC or WMM .COF)",
                     source, l.number);
  }
  throw InputError("the coefficient file is empty", source);
}

}  // namespace magcal::field
