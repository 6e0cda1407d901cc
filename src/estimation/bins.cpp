// Bins of samples: calendar bins of the sample times, or the distinct values of a column.
#include "magcal/estimation/bins.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <sstream>
#include <string>

#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/time.h"

namespace magcal {
namespace {

/// Year and month of a Unix time (UTC).
void YearMonth(double unix_s, int* year, int* month) {
  const std::string iso = FormatIso8601Utc(std::floor(unix_s / kSecondsPerDay) * kSecondsPerDay, 0);
  *year = std::stoi(iso.substr(0, 4));
  *month = std::stoi(iso.substr(5, 2));
}

/// The time bin key of `t_s` and its bounds [begin, end) (s) and label.
long long TimeKey(const BinSpec& spec, double t_s, double* begin_s, double* end_s,
                  std::string* label) {
  const long long day = static_cast<long long>(std::floor(t_s / kSecondsPerDay));
  switch (spec.kind) {
    case BinKind::kWeek: {
      // 1970-01-01 was a Thursday: Monday-based weeks start at day ≡ 4 (mod 7).
      const long long week = static_cast<long long>(std::floor((day - 4) / 7.0));
      const double b = static_cast<double>(week * 7 + 4) * kSecondsPerDay;
      *begin_s = b;
      *end_s = b + 7 * kSecondsPerDay;
      if (label) {
        // ISO week-numbering year: the year of the week's Thursday.
        const double thursday = b + 3 * kSecondsPerDay;
        int y = 0, m = 0;
        YearMonth(thursday, &y, &m);
        const double jan1 = static_cast<double>(DaysFromCivil(y, 1, 1)) * kSecondsPerDay;
        const int w = static_cast<int>(std::floor((thursday - jan1) / kSecondsPerDay / 7.0)) + 1;
        *label = std::to_string(y) + "-W" + (w < 10 ? "0" : "") + std::to_string(w);
      }
      return week;
    }
    case BinKind::kMonth: {
      int y = 0, m = 0;
      YearMonth(t_s, &y, &m);
      *begin_s = static_cast<double>(DaysFromCivil(y, m, 1)) * kSecondsPerDay;
      *end_s =
          static_cast<double>(m == 12 ? DaysFromCivil(y + 1, 1, 1) : DaysFromCivil(y, m + 1, 1)) *
          kSecondsPerDay;
      if (label) *label = FormatIso8601Utc(*begin_s, 0).substr(0, 7);
      return static_cast<long long>(y) * 12 + (m - 1);
    }
    default: {
      const double width = spec.width_days * kSecondsPerDay;
      const long long key = static_cast<long long>(std::floor(t_s / width));
      *begin_s = static_cast<double>(key) * width;
      *end_s = static_cast<double>(key + 1) * width;
      if (label) {
        *label = FormatIso8601Utc(*begin_s, spec.width_days == std::floor(spec.width_days) ? 0 : 3);
        if (spec.width_days == 1.0) *label = label->substr(0, 10);
      }
      return key;
    }
  }
}

}  // namespace

std::string_view ToString(BinKind kind) {
  switch (kind) {
    case BinKind::kDays:
      return "days";
    case BinKind::kWeek:
      return "week";
    case BinKind::kMonth:
      return "month";
    case BinKind::kColumn:
      return "column";
  }
  return "?";
}

BinSpec BinSpec::Parse(std::string_view text) {
  BinSpec spec;
  if (text == "day" || text == "days") return spec;
  if (text == "week") {
    spec.kind = BinKind::kWeek;
    return spec;
  }
  if (text == "month") {
    spec.kind = BinKind::kMonth;
    return spec;
  }
  double d = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), d);
  if (ec == std::errc() && ptr == text.data() + text.size()) {
    spec.width_days = d;
    return spec;
  }
  spec.kind = BinKind::kColumn;
  spec.column = std::string(text);
  return spec;
}

namespace {

/// Refuses more bins than kMaxBins: each bin holds its own parameters, 1σ and block of the
/// normal equations, so 10^5 bins would take gigabytes before the fit could say it is unsupported.
void CheckBinCount(std::size_t bins, const std::string& what) {
  if (bins <= static_cast<std::size_t>(kMaxBins)) return;
  throw InputError("bins: " + std::to_string(bins) + " " + what + " exceed the limit of " +
                   std::to_string(kMaxBins) +
                   " bins: use wider bins, bins by a coarser column, or --drift for a slow "
                   "linear change");
}

}  // namespace

bool BinSpec::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (kind == BinKind::kDays && !(width_days > 0 && std::isfinite(width_days))) {
    return fail("the bin width must be a positive number of days");
  }
  if (kind == BinKind::kDays &&
      !(width_days >= kMinBinWidthDays && width_days <= kMaxBinWidthDays)) {
    return fail("a bin width of " + FormatSignificant(width_days, 4) +
                " days is outside 1 s .. 100 years (" + FormatSignificant(kMinBinWidthDays, 3) +
                " .. " + FormatSignificant(kMaxBinWidthDays, 6) + " days)");
  }
  if (kind == BinKind::kColumn && column.empty()) return fail("a column bin needs a column name");
  return true;
}

BinAssignment AssignTimeBins(const Eigen::VectorXd& time_s, const BinSpec& spec) {
  std::string why;
  if (!spec.IsValid(&why)) throw InputError("bins: " + why);
  if (spec.kind == BinKind::kColumn) throw InputError("bins: a column bin is not a time bin");
  BinAssignment out;
  out.spec = spec;
  out.bin_of.assign(static_cast<std::size_t>(time_s.size()), -1);
  std::map<long long, std::vector<Eigen::Index>> members;
  std::map<long long, BinInfo> info;
  for (Eigen::Index i = 0; i < time_s.size(); ++i) {
    if (!std::isfinite(time_s[i])) {
      throw InputError("bins: the time of sample " + std::to_string(i + 1) + " is not finite");
    }
    BinInfo b;
    const long long key = TimeKey(spec, time_s[i], &b.begin_s, &b.end_s, nullptr);
    if (!info.count(key)) {
      TimeKey(spec, time_s[i], &b.begin_s, &b.end_s, &b.label);
      info[key] = b;
    }
    members[key].push_back(i);
  }
  CheckBinCount(info.size(), "time bins of " + FormatSignificant(spec.width_days, 4) + " days");
  for (auto& [key, b] : info) {
    const int index = out.num_bins();
    b.num_samples = static_cast<Eigen::Index>(members[key].size());
    for (Eigen::Index i : members[key]) out.bin_of[static_cast<std::size_t>(i)] = index;
    out.bins.push_back(b);
  }
  return out;
}

BinAssignment AssignColumnBins(const Eigen::VectorXd& values, const Eigen::VectorXd& time_s,
                               const BinSpec& spec) {
  BinAssignment out;
  out.spec = spec;
  out.bin_of.assign(static_cast<std::size_t>(values.size()), -1);
  std::map<double, std::vector<Eigen::Index>> members;
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw InputError("bins: the value of sample " + std::to_string(i + 1) + " is not finite", "",
                       0, spec.column);
    }
    members[values[i]].push_back(i);
  }
  CheckBinCount(members.size(), "distinct values of " +
                                    (spec.column.empty() ? std::string("the bins") : spec.column));
  const bool timed = time_s.size() == values.size();
  for (const auto& [value, idx] : members) {
    BinInfo b;
    std::ostringstream label;
    label.precision(17);
    label << (spec.column.empty() ? "bin" : spec.column) << '=' << value;
    b.label = label.str();
    b.column_value = value;
    b.num_samples = static_cast<Eigen::Index>(idx.size());
    if (timed) {
      double lo = time_s[idx.front()], hi = lo;
      for (Eigen::Index i : idx) {
        lo = std::min(lo, time_s[i]);
        hi = std::max(hi, time_s[i]);
      }
      b.begin_s = lo;
      b.end_s = hi + 1e-9 * std::abs(hi) + 1e-9;
    }
    for (Eigen::Index i : idx) out.bin_of[static_cast<std::size_t>(i)] = out.num_bins();
    out.bins.push_back(b);
  }
  return out;
}

int FindTimeBin(const BinAssignment& bins, double t_s) {
  for (int j = 0; j < bins.num_bins(); ++j) {
    const BinInfo& b = bins.bins[static_cast<std::size_t>(j)];
    if (t_s >= b.begin_s && t_s < b.end_s) return j;
  }
  return -1;
}

}  // namespace magcal
