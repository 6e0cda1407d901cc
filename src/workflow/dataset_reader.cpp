#include "magcal/workflow/dataset_reader.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "magcal/core/error.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/flight_log.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/units.h"
#include "magcal/workflow/log_dataset.h"
#include "magcal/workflow/reference_model.h"

namespace magcal::workflow {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string Plural(std::size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

}  // namespace

bool DatasetOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!field_columns.empty() && field_columns.size() != 3) {
    return fail("--field-columns needs exactly three names (x,y,z)");
  }
  if (!units.empty()) {
    try {
      if (io::ParseFieldUnit(units) == io::FieldUnit::kCounts &&
          !(std::isfinite(counts_scale_nT) && counts_scale_nT > 0)) {
        return fail("--units counts needs --counts-scale (nT per count, > 0)");
      }
    } catch (const InputError& e) {
      return fail(e.message());
    }
  }
  if (!(std::isfinite(max_gap_s) && max_gap_s >= 0)) return fail("--max-gap must be >= 0");
  if (log_instance < 0) return fail("--log-instance must be >= 0");
  switch (reference) {
    case ReferenceSource::kColumn:
      if (ref_column.empty()) return fail("a reference column needs its name (--ref-column)");
      break;
    case ReferenceSource::kConstant:
      if (!(std::isfinite(ref_constant_nT) && ref_constant_nT > 0)) {
        return fail("--ref-constant must be a positive field magnitude in nT");
      }
      break;
    case ReferenceSource::kModel:
      if (ref_model.empty()) return fail("--ref-model needs igrf, wmm or a coefficient file");
      if (!position_columns.empty() && position_columns.size() != 3) {
        return fail("--position-columns needs exactly three names");
      }
      break;
    default:
      break;
  }
  return true;
}

double ResolveFieldScale(const DatasetOptions& options, const std::vector<std::string>& field_names,
                         const std::string& source, std::string* unit_name) {
  std::optional<io::FieldUnit> from_names;
  for (const auto& n : field_names) {
    const auto u = io::UnitFromColumnName(n);
    if (from_names && u && *u != *from_names) {
      throw InputError("the field columns declare different units (" + field_names[0] + ", " +
                           field_names[1] + ", " + field_names[2] + ")",
                       source);
    }
    if (u) from_names = u;
  }
  io::FieldUnit unit = io::FieldUnit::kNanotesla;
  if (!options.units.empty()) {
    unit = io::ParseFieldUnit(options.units);
    if (from_names && *from_names != unit) {
      throw InputError("contradictory units: the column names say " +
                           std::string(ToString(*from_names)) + " but --units " + options.units +
                           " was given; drop --units or rename the columns",
                       source);
    }
  } else if (from_names) {
    unit = *from_names;
  }
  if (unit == io::FieldUnit::kCounts && !(options.counts_scale_nT > 0)) {
    throw InputError(
        "the field is in raw counts: give the scale with --counts-scale (nT per count)", source);
  }
  if (unit_name) *unit_name = std::string(ToString(unit));
  return io::NanoteslaPerUnit(unit, options.counts_scale_nT);
}

LoadedDataset LoadDataset(const std::string& path, const DatasetOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  if (io::DetectLogFile(path) != io::LogFormat::kUnknown) return LoadLogDataset(path, options);
  io::CsvOptions csv;
  csv.compute_sha256 = options.compute_checksum;
  io::CsvReader reader(path, csv);
  const std::string& src = reader.source();
  const auto& header = reader.header();

  LoadedDataset out;
  CalibrationMetadata& meta = out.meta;
  meta.input_file = path == "-" ? "<stdin>" : path;

  const std::array<int, 3> fc = io::FindFieldColumns(header, options.field_columns, src);
  std::vector<std::string> field_names;
  for (int c : fc) field_names.push_back(header[static_cast<std::size_t>(c)]);
  meta.field_columns = field_names;
  const double scale = ResolveFieldScale(options, field_names, src, &meta.field_unit);
  meta.field_scale_to_nT = scale;

  const bool need_time =
      !options.telemetry_file.empty() || options.reference == ReferenceSource::kModel;
  int tcol = io::FindTimeColumn(header, options.time_column, src);
  // A detected time column nothing needs is optional: if a cell cannot be read as a time (e.g. a
  // local-format "date"), the times are ignored with a warning instead of failing the read.
  const bool time_optional = !need_time && options.time_column.empty();
  if (need_time && tcol < 0) {
    throw InputError(
        "no time column (tried unix_s, time_s, time, t, timestamp, time_utc, utc, "
        "datetime, date): a telemetry merge or a field model needs one; name it "
        "with --time-column",
        src);
  }

  // Telemetry channels: in this file, else in the telemetry file.
  std::vector<int> aux_here;         // column per channel in this file, -1 if elsewhere
  std::vector<std::string> aux_far;  // channels read from the telemetry file
  for (const auto& name : options.aux_columns) {
    const int c = reader.FindColumn(name);
    if (c < 0 && options.telemetry_file.empty()) reader.RequireColumn(name, "telemetry channel");
    aux_here.push_back(c);
    if (c < 0) aux_far.push_back(name);
  }
  int ref_col = -1;
  double ref_scale = scale;
  bool ref_far = false;
  if (options.reference == ReferenceSource::kColumn) {
    ref_col = reader.FindColumn(options.ref_column);
    if (ref_col < 0 && options.telemetry_file.empty()) {
      reader.RequireColumn(options.ref_column, "reference magnitude");
    }
    if (ref_col < 0) {
      ref_far = true;
      aux_far.push_back(options.ref_column);
    }
    if (auto u = io::UnitFromColumnName(options.ref_column))
      ref_scale = io::NanoteslaPerUnit(*u, options.counts_scale_nT);
    if (!(ref_scale > 0)) {
      throw InputError("the reference column is in counts: name its unit (e.g. bref_nT)", src, 0,
                       options.ref_column);
    }
  }

  std::unique_ptr<PositionColumns> positions;
  if (options.reference == ReferenceSource::kModel && options.tle_file.empty()) {
    positions = std::make_unique<PositionColumns>(
        FindPositionColumns(header, options.position_columns, src));
  }

  // One pass over the rows, converting only the columns this data set uses (in parallel).
  const std::size_t k_here = static_cast<std::size_t>(
      std::count_if(aux_here.begin(), aux_here.end(), [](int c) { return c >= 0; }));
  std::vector<io::CsvColumn> want;
  for (int c : fc) want.push_back({c, false, scale, false});
  for (int c : aux_here) {
    if (c >= 0) want.push_back({c, false, 1.0, false});
  }
  if (ref_col >= 0) want.push_back({ref_col, false, ref_scale, false});
  const std::size_t time_at = want.size();
  if (tcol >= 0) want.push_back({tcol, true, 1.0, time_optional});
  const std::size_t pos_at = want.size();
  if (positions) {
    for (int c : positions->index) want.push_back({c, false, 1.0, false});
  }
  io::CsvColumns table = reader.ReadColumns(want, options.progress);
  if (options.compute_checksum) meta.input_sha256 = reader.Sha256Hex();
  if (tcol >= 0 && !table.dropped[time_at].empty()) {
    out.warnings.push_back("times ignored (not needed): " + table.dropped[time_at]);
    tcol = -1;
  }
  const std::size_t n = table.rows;
  if (n == 0) {
    throw InputError("no data rows: the file has a header but no samples", src);
  }

  // Into the final arrays, one block at a time (each freed once copied).
  Dataset& d = out.data;
  d.source = src;
  const Eigen::Index N = static_cast<Eigen::Index>(n);
  const Eigen::Index K = static_cast<Eigen::Index>(options.aux_columns.size());
  d.raw_nT.resize(3, N);
  d.aux.setZero(K, N);
  if (ref_col >= 0) d.ref_nT.resize(N);
  if (tcol >= 0) d.time_s.resize(N);
  Eigen::Matrix3Xd pos(3, positions ? N : 0);
  out.lines.resize(n);
  std::vector<Eigen::Index> aux_row;  // row of d.aux for each column read here
  for (Eigen::Index k = 0; k < K; ++k) {
    if (aux_here[static_cast<std::size_t>(k)] >= 0) aux_row.push_back(k);
  }
  const std::size_t w = table.width;
  Eigen::Index i = 0;
  for (io::CsvBlock& b : table.blocks) {
    for (std::size_t r = 0; r < b.rows; ++r, ++i) {
      const double* v = b.values.data() + r * w;
      d.raw_nT(0, i) = v[0];
      d.raw_nT(1, i) = v[1];
      d.raw_nT(2, i) = v[2];
      for (std::size_t a = 0; a < k_here; ++a) d.aux(aux_row[a], i) = v[3 + a];
      if (ref_col >= 0) d.ref_nT[i] = v[3 + k_here];
      if (tcol >= 0) d.time_s[i] = v[time_at];
      if (positions) {
        pos(0, i) = v[pos_at];
        pos(1, i) = v[pos_at + 1];
        pos(2, i) = v[pos_at + 2];
      }
      out.lines[static_cast<std::size_t>(i)] = b.lines[r];
    }
    b = io::CsvBlock();
  }

  // Plausibility of the unit, on the median magnitude as written in the file.
  if (options.check_units) {
    std::vector<double> mag(n);
    for (std::size_t j = 0; j < n; ++j) {
      const Eigen::Index c = static_cast<Eigen::Index>(j);
      mag[j] = std::sqrt(d.raw_nT(0, c) * d.raw_nT(0, c) + d.raw_nT(1, c) * d.raw_nT(1, c) +
                         d.raw_nT(2, c) * d.raw_nT(2, c)) /
               scale;
    }
    io::CheckFieldMagnitude(Median(std::move(mag)), io::ParseFieldUnit(meta.field_unit),
                            options.counts_scale_nT, src);
  }

  for (const auto& name : options.aux_columns) {
    const int c = reader.FindColumn(name);
    d.aux_names.push_back(c >= 0 ? header[static_cast<std::size_t>(c)] : name);
  }

  // Telemetry merge.
  std::vector<bool> keep(n, true);
  if (!options.telemetry_file.empty() && !aux_far.empty()) {
    const io::TimeSeries ts =
        io::ReadTimeSeries(options.telemetry_file, aux_far, options.telemetry_time_column);
    io::MergeOptions mo;
    mo.max_gap_s = options.max_gap_s;
    const io::MergeResult mr = io::Interpolate(ts, d.time_s, mo);
    Eigen::Index far = 0;
    for (Eigen::Index k = 0; k < K; ++k) {
      if (aux_here[static_cast<std::size_t>(k)] >= 0) continue;
      d.aux.row(k) = mr.values.row(far);
      d.aux_names[static_cast<std::size_t>(k)] = ts.names[static_cast<std::size_t>(far)];
      ++far;
    }
    if (ref_far) d.ref_nT = mr.values.row(far).transpose() * ref_scale;
    for (std::size_t i = 0; i < n; ++i) keep[i] = mr.valid[i];
    const std::size_t dropped = mr.outside_span + mr.in_gap;
    if (dropped == n) {
      throw InputError("no sample remains after merging the telemetry from " + ts.source + ": " +
                           Plural(mr.outside_span, "sample") +
                           " lie outside the telemetry's time span and " +
                           Plural(mr.in_gap, "sample") + " in gaps longer than " +
                           std::to_string(mr.max_gap_used_s) +
                           " s (telemetry is never extrapolated; check that both files use the "
                           "same time base, or raise --max-gap)",
                       src);
    }
    if (dropped > 0) {
      out.warnings.push_back("dropped " + Plural(dropped, "sample") + " of " + std::to_string(n) +
                             " without telemetry: " + std::to_string(mr.outside_span) +
                             " outside the telemetry's time span, " + std::to_string(mr.in_gap) +
                             " in " + Plural(mr.num_gaps, "gap") + " longer than " +
                             std::to_string(mr.max_gap_used_s) + " s (never extrapolated)");
    }
  } else if (!aux_far.empty()) {
    throw InputError("internal: telemetry channel without a telemetry file", src);
  }

  // Reference magnitude.
  switch (options.reference) {
    case ReferenceSource::kColumn:
      meta.reference_source = "column";
      meta.reference_detail = options.ref_column;
      break;
    case ReferenceSource::kConstant:
      meta.reference_source = "constant";
      meta.reference_constant_nT = options.ref_constant_nT;
      d.ref_nT = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), options.ref_constant_nT);
      break;
    case ReferenceSource::kUnknownConstant:
      meta.reference_source = "unknown-constant";
      break;
    case ReferenceSource::kModel: {
      meta.reference_source = "model";
      meta.reference_detail = options.ref_model;
      if (!options.tle_file.empty()) meta.reference_detail += " along TLE " + options.tle_file;
      d.ref_nT = ReferenceMagnitudes(options.ref_model, options.tle_file, positions.get(), pos,
                                     d.time_s, src);
      break;
    }
    case ReferenceSource::kNone:
      meta.reference_source = "none";
      break;
  }

  // Drop samples without telemetry.
  if (std::find(keep.begin(), keep.end(), false) != keep.end()) {
    std::vector<Eigen::Index> idx;
    for (std::size_t i = 0; i < n; ++i) {
      if (keep[i]) idx.push_back(static_cast<Eigen::Index>(i));
    }
    Dataset s;
    s.source = d.source;
    s.aux_names = d.aux_names;
    s.raw_nT = d.raw_nT(Eigen::all, idx);
    if (d.time_s.size()) s.time_s = d.time_s(idx);
    s.aux = d.aux(Eigen::all, idx);
    if (d.ref_nT.size()) s.ref_nT = d.ref_nT(idx);
    std::vector<std::size_t> lines;
    for (auto i : idx) lines.push_back(out.lines[static_cast<std::size_t>(i)]);
    out.lines = std::move(lines);
    d = std::move(s);
  }

  // Non-finite values were refused by the reader; this checks the assembled set (e.g. a model).
  d.Validate();
  meta.channel_names = d.aux_names;
  meta.channel_units.assign(d.aux_names.size(), "");
  return out;
}

}  // namespace magcal::workflow
