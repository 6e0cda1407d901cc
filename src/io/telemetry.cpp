#include "magcal/io/telemetry.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "magcal/core/error.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/row_order.h"
#include "magcal/io/time_column.h"

namespace magcal::io {

bool MergeOptions::IsValid(std::string* why) const {
  if (!(std::isfinite(max_gap_s) && max_gap_s >= 0.0)) {
    if (why) *why = "max_gap_s must be finite and >= 0 (0 chooses 3 x the median spacing)";
    return false;
  }
  return true;
}

TimeSeries ReadTimeSeries(const std::string& path, const std::vector<std::string>& columns,
                          const std::string& time_column) {
  TimeSeriesOptions o;
  o.time_column = time_column;
  return ReadTimeSeries(path, columns, o);
}

TimeSeries ReadTimeSeries(const std::string& path, const std::vector<std::string>& columns,
                          const TimeSeriesOptions& options) {
  CsvReader reader(path);
  TimeSeries ts;
  ts.source = reader.source();
  const int tcol = FindTimeColumn(reader.header(), options.time_column, reader.source());
  if (tcol < 0) {
    throw InputError("no time column in the telemetry file (tried " + TimeColumnNamesText() +
                         "); name it with --telemetry-time-column",
                     reader.source());
  }
  ts.time_column = reader.header()[static_cast<std::size_t>(tcol)];
  TimeBase base = ResolveTimeBase(ts.time_column, options.time_units, options.time_offset,
                                  reader.source());
  std::vector<int> cols;
  for (const auto& c : columns) {
    int col = FindChannelColumn(reader.header(), c);  // "i_px" finds "i_px_A"
    if (col < 0) col = reader.RequireColumn(c, "telemetry channel");
    cols.push_back(col);
    const std::string& written = reader.header()[static_cast<std::size_t>(col)];
    ts.names.push_back(FindName({written}, c) == 0 ? written : c);
    ts.columns.push_back(written);
  }
  std::vector<double> values, times, row(cols.size());
  LineNumbers lines;
  std::vector<std::size_t> skipped;
  while (reader.Next()) {
    double t = 0.0;
    try {
      t = base.Read(reader, tcol);
      for (std::size_t k = 0; k < cols.size(); ++k) row[k] = reader.Number(cols[k]);
    } catch (const InputError& e) {
      if (!options.skip_bad_rows) {
        throw InputError(e.message() + " (--skip-bad-rows skips such rows, reporting them)",
                         e.file(), e.line(), e.column());
      }
      skipped.push_back(reader.line());
      continue;
    }
    times.push_back(t);
    values.insert(values.end(), row.begin(), row.end());
    lines.push_back(reader.line());
  }
  if (!skipped.empty()) {
    std::string list;
    for (std::size_t i = 0; i < skipped.size() && i < 50; ++i) {
      list += (i ? ", " : "") + std::to_string(skipped[i]);
    }
    if (skipped.size() > 50) list += ", ...";
    ts.warnings.push_back(ts.source + ": skipped " + std::to_string(skipped.size()) +
                          " telemetry row(s) with a bad cell (lines " + list + ")");
  }
  const std::size_t width = cols.size();
  const auto same_row = [&](std::size_t a, std::size_t b) {
    return std::equal(values.begin() + static_cast<std::ptrdiff_t>(a * width),
                      values.begin() + static_cast<std::ptrdiff_t>((a + 1) * width),
                      values.begin() + static_cast<std::ptrdiff_t>(b * width));
  };
  const RowOrder order = OrderRows(times, same_row, lines, ts.source);
  for (auto& w : order.Warnings(ts.source)) ts.warnings.push_back(w);
  const std::size_t kept = order.kept(times.size());
  if (kept < 2) {
    throw InputError("the telemetry file has " + std::to_string(kept) +
                         " usable data rows: at least two are needed to interpolate",
                     reader.source());
  }
  const std::size_t k = cols.size();
  ts.values.resize(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(kept));
  for (std::size_t j = 0; j < kept; ++j) {
    const std::size_t i = order.row(j);
    ts.time_s.push_back(times[i]);
    for (std::size_t c = 0; c < k; ++c) {
      ts.values(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(j)) = values[i * k + c];
    }
  }
  return ts;
}

double EffectiveMaxGap(const TimeSeries& series, double max_gap_s) {
  if (max_gap_s > 0.0) return max_gap_s;
  std::vector<double> dt;
  dt.reserve(series.time_s.size());
  for (std::size_t i = 1; i < series.time_s.size(); ++i) {
    dt.push_back(series.time_s[i] - series.time_s[i - 1]);
  }
  if (dt.empty()) return 0.0;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return 3.0 * dt[dt.size() / 2];
}

bool InterpolateAt(const TimeSeries& s, double t, double max_gap_s, std::size_t* hint,
                   Eigen::Ref<Eigen::VectorXd> values) {
  const auto& ts = s.time_s;
  const std::size_t m = ts.size();
  if (m < 2 || !(t >= ts.front() && t <= ts.back())) return false;
  std::size_t i = hint ? *hint : 0;
  if (i + 1 >= m) i = m - 2;
  // Monotone queries move the hint by a step or two; otherwise binary search.
  if (!(ts[i] <= t && t <= ts[i + 1])) {
    if (i + 2 < m && ts[i + 1] <= t && t <= ts[i + 2]) {
      ++i;
    } else {
      auto it = std::upper_bound(ts.begin(), ts.end(), t);
      i = static_cast<std::size_t>(it - ts.begin());
      i = i == 0 ? 0 : i - 1;
      if (i + 1 >= m) i = m - 2;
    }
  }
  if (hint) *hint = i;
  const double t0 = ts[i], t1 = ts[i + 1];
  if (t == t0 || t == t1) {  // exactly on a telemetry sample: no interpolation needed
    values = s.values.col(static_cast<Eigen::Index>(t == t0 ? i : i + 1));
    return true;
  }
  if (t1 - t0 > max_gap_s) return false;
  const double w = (t - t0) / (t1 - t0);
  values = (1.0 - w) * s.values.col(static_cast<Eigen::Index>(i)) +
           w * s.values.col(static_cast<Eigen::Index>(i + 1));
  return true;
}

MergeResult Interpolate(const TimeSeries& series, const Eigen::Ref<const Eigen::VectorXd>& times_s,
                        const MergeOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why, "--max-gap");
  if (series.time_s.size() < 2) {
    throw InputError("telemetry needs at least two samples to interpolate", series.source);
  }
  MergeResult r;
  r.max_gap_used_s = EffectiveMaxGap(series, options.max_gap_s);
  for (std::size_t i = 1; i < series.time_s.size(); ++i) {
    if (series.time_s[i] - series.time_s[i - 1] > r.max_gap_used_s) ++r.num_gaps;
  }
  const Eigen::Index k = series.values.rows();
  const Eigen::Index n = times_s.size();
  r.values.setConstant(k, n, std::numeric_limits<double>::quiet_NaN());
  r.valid.assign(static_cast<std::size_t>(n), false);
  std::size_t hint = 0;
  Eigen::VectorXd v(k);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double t = times_s[j];
    if (!(t >= series.time_s.front() && t <= series.time_s.back())) {
      ++r.outside_span;
      continue;
    }
    if (!InterpolateAt(series, t, r.max_gap_used_s, &hint, v)) {
      ++r.in_gap;
      continue;
    }
    r.values.col(j) = v;
    r.valid[static_cast<std::size_t>(j)] = true;
  }
  return r;
}

}  // namespace magcal::io
