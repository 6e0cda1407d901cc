#pragma once
// Bins of samples for parameters that change with time: calendar bins of the sample times (UTC
// days, ISO weeks, months, or blocks of D days) or the distinct values of a column (a pass id, a
// data-set id). A binned fit (binned_fit.h) estimates some parameters per bin and shares the rest.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace magcal {

/// How samples are grouped.
enum class BinKind {
  kDays,    ///< blocks of BinSpec::width_days UTC days, aligned to 1970-01-01T00:00Z
  kWeek,    ///< ISO weeks (Monday 00:00 UTC to the next Monday)
  kMonth,   ///< calendar months (UTC)
  kColumn,  ///< one bin per distinct value of a column (BinSpec::column)
};
std::string_view ToString(BinKind kind);  ///< "days", "week", "month", "column"

/// Bounds of a bin spec: widths from 1 s to 100 years (a narrower or wider bin is a mistyped
/// flag: 1e-300 or 1e308 days), and at most kMaxBins bins per fit (each bin carries its own
/// parameters; more would take gigabytes before the fit could refuse them).
inline constexpr double kMinBinWidthDays = 1.0 / 86400.0;
inline constexpr double kMaxBinWidthDays = 36525.0;
inline constexpr int kMaxBins = 5000;

/// What a binned fit bins by. Plain struct with documented defaults.
struct BinSpec {
  BinKind kind = BinKind::kDays;
  /// Width of a kDays bin (days, > 0; default 1 = UTC days). Times are Unix UTC seconds, or
  /// seconds from an arbitrary start (then "days" count from that start).
  double width_days = 1.0;
  /// The column whose values define the bins (kColumn); its values must be finite.
  std::string column;
  /// Parses "day", "week", "month", "D" (a number of days, e.g. "7" or "0.5") or any other text
  /// as a column name.
  static BinSpec Parse(std::string_view text);
  bool IsValid(std::string* why = nullptr) const;
};

/// One bin: its label and bounds.
struct BinInfo {
  std::string label;  ///< "2010-12-03" (day), "2010-W49" (week), "2010-12" (month), "pass=3"
  /// Time bounds [begin, end) (s, the data's time base): the calendar bin for time bins; for a
  /// column bin the first and last sample time (end = last + 1e-9·|last| + 1e-9, so inclusive).
  double begin_s = 0.0, end_s = 0.0;
  double column_value = 0.0;  ///< the column's value (kColumn), else 0
  Eigen::Index num_samples = 0;
};

/// Which bin each sample belongs to.
struct BinAssignment {
  BinSpec spec;
  std::vector<BinInfo> bins;  ///< sorted by begin_s (time bins) or by value (column bins)
  std::vector<int> bin_of;    ///< N bin indices, or −1 for a sample in no bin (not used)
  int num_bins() const { return static_cast<int>(bins.size()); }
};

/// Bins of the sample times `time_s` (s) for a time BinSpec; empty bins are left out. Throws
/// InputError for a column spec, an invalid spec, or non-finite times.
BinAssignment AssignTimeBins(const Eigen::VectorXd& time_s, const BinSpec& spec);

/// Bins of the distinct values of `values` (one per sample); `time_s` (may be empty) gives each
/// bin its time span. Throws InputError for non-finite values.
BinAssignment AssignColumnBins(const Eigen::VectorXd& values, const Eigen::VectorXd& time_s,
                               const BinSpec& spec);

/// The bin of time `t_s` under `bins` (time bins, by bounds), or −1 when it is in none.
int FindTimeBin(const BinAssignment& bins, double t_s);

}  // namespace magcal
