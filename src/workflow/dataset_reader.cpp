#include "magcal/workflow/dataset_reader.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "magcal/core/error.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/row_order.h"
#include "magcal/io/sha256.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/time_column.h"
#include "magcal/io/units.h"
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

std::string Seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g s", s);
  return b;
}

// The columns of one pass over the rows, in the order they are stored per sample.
struct RowColumns {
  std::array<int, 3> field{-1, -1, -1};
  std::vector<int> aux;  // channels in this file
  int ref = -1;
  int time = -1;
  std::array<int, 3> pos{-1, -1, -1};
  bool has_pos = false;
};

// One row read into a sample's values; false (with the message) if a cell is bad.
struct RowValues {
  std::array<double, 3> raw{};
  std::vector<double> aux;
  double ref = 0.0, time = 0.0;
  std::array<double, 3> pos{};
};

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
  if (!aux_units.empty() && aux_units.size() != aux_columns.size()) {
    return fail("--aux-units needs one unit per --aux channel (" +
                std::to_string(aux_columns.size()) + "), got " +
                std::to_string(aux_units.size()));
  }
  if (!(std::isfinite(max_gap_s) && max_gap_s >= 0)) return fail("--max-gap must be >= 0");
  if (!(std::isfinite(tle_max_age_days) && tle_max_age_days >= 0)) {
    return fail("--tle-max-age must be >= 0 days (0: never refuse)");
  }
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

namespace {

// The state of one load, shared by its steps.
struct Loader {
  const DatasetOptions& o;
  io::CsvReader reader;
  LoadedDataset out;
  RowColumns cols;
  double scale = 1.0, ref_scale = 1.0;
  bool ref_far = false, time_optional = false;
  std::vector<std::string> aux_far;
  std::vector<int> aux_here;  // per channel: column in this file or -1
  std::unique_ptr<PositionColumns> positions;
  io::TimeBase time_base;
  // Per sample, as read.
  std::vector<double> raw, aux, ref, time, pos;
  std::vector<std::uint64_t> hashes;
  std::vector<std::size_t> skipped;  // lines of skipped rows

  Loader(const std::string& path, const DatasetOptions& options) : o(options), reader(path) {}
  const std::string& src() const { return reader.source(); }

  void ResolveColumns();
  void ReadRows();
  void Reorder();
  void MergeTelemetry(Dataset& d, std::vector<bool>* keep);
  void Reference(Dataset& d);
};

void Loader::ResolveColumns() {
  const auto& header = reader.header();
  CalibrationMetadata& meta = out.meta;
  cols.field = io::FindFieldColumns(header, o.field_columns, src());
  std::vector<std::string> field_names;
  for (int c : cols.field) field_names.push_back(header[static_cast<std::size_t>(c)]);
  meta.field_columns = field_names;
  scale = ResolveFieldScale(o, field_names, src(), &meta.field_unit);
  meta.field_scale_to_nT = scale;

  const bool need_time = !o.telemetry_file.empty() || o.reference == ReferenceSource::kModel;
  cols.time = io::FindTimeColumn(header, o.time_column, src());
  time_optional = !need_time && o.time_column.empty();
  if (need_time && cols.time < 0) {
    throw InputError(
        "no time column (tried " + io::TimeColumnNamesText() +
            "): a telemetry merge or a field model needs one; name it with --time-column",
        src());
  }
  if (cols.time >= 0) {
    time_base = io::ResolveTimeBase(header[static_cast<std::size_t>(cols.time)], o.time_units,
                                    o.time_offset, src());
    meta.time_column = header[static_cast<std::size_t>(cols.time)];
    meta.time_unit = time_base.unit;
    meta.time_offset = o.time_offset;
  }

  for (std::size_t k = 0; k < o.aux_columns.size(); ++k) {
    const std::string& name = o.aux_columns[k];
    const int c = reader.FindColumn(name);
    if (c < 0 && o.telemetry_file.empty()) reader.RequireColumn(name, "telemetry channel");
    aux_here.push_back(c);
    if (c >= 0) cols.aux.push_back(c);
    if (c < 0) aux_far.push_back(name);
    meta.channel_units.push_back(
        io::ResolveChannelUnit(name, o.aux_units.empty() ? std::string() : o.aux_units[k],
                               src()));
  }
  ref_scale = scale;
  if (o.reference == ReferenceSource::kColumn) {
    cols.ref = reader.FindColumn(o.ref_column);
    if (cols.ref < 0 && o.telemetry_file.empty()) {
      reader.RequireColumn(o.ref_column, "reference magnitude");
    }
    if (cols.ref < 0) {
      ref_far = true;
      aux_far.push_back(o.ref_column);
    }
    if (auto u = io::UnitFromColumnName(o.ref_column))
      ref_scale = io::NanoteslaPerUnit(*u, o.counts_scale_nT);
    if (!(ref_scale > 0)) {
      throw InputError("the reference column is in counts: name its unit (e.g. bref_nT)", src(),
                       0, o.ref_column);
    }
  }
  if (o.reference == ReferenceSource::kModel && o.tle_file.empty()) {
    positions = std::make_unique<PositionColumns>(
        FindPositionColumns(header, o.position_columns, o.position_units, src()));
    cols.pos = positions->index;
    cols.has_pos = true;
    meta.position_columns.assign(positions->names.begin(), positions->names.end());
    meta.position_units = positions->UnitsText();
  }
}

void Loader::ReadRows() {
  constexpr std::size_t kMaxSkippedListed = 50;
  RowValues v;
  v.aux.resize(cols.aux.size());
  while (reader.Next()) {
    bool time_ok = true;
    try {
      for (int k = 0; k < 3; ++k) v.raw[k] = reader.Number(cols.field[k]) * scale;
      for (std::size_t k = 0; k < cols.aux.size(); ++k) v.aux[k] = reader.Number(cols.aux[k]);
      if (cols.ref >= 0) v.ref = reader.Number(cols.ref) * ref_scale;
      if (cols.has_pos) {
        for (int k = 0; k < 3; ++k) v.pos[k] = reader.Number(cols.pos[k]);
      }
      if (cols.time >= 0) {
        try {
          v.time = time_base.Read(reader, cols.time);
        } catch (const InputError& e) {
          if (!time_optional) throw;
          out.warnings.push_back("times ignored (not needed): " + std::string(e.what()));
          cols.time = -1;
          time.clear();
          out.meta.time_column.clear();
          time_ok = false;
        }
      }
    } catch (const InputError& e) {
      if (!o.skip_bad_rows) {
        throw InputError(e.message() + " (--skip-bad-rows skips such rows, reporting them)",
                         e.file(), e.line(), e.column());
      }
      skipped.push_back(reader.line());
      if (skipped.size() <= 3) out.warnings.push_back("skipped: " + std::string(e.what()));
      continue;
    }
    raw.insert(raw.end(), v.raw.begin(), v.raw.end());
    aux.insert(aux.end(), v.aux.begin(), v.aux.end());
    if (cols.ref >= 0) ref.push_back(v.ref);
    if (cols.time >= 0 && time_ok) time.push_back(v.time);
    if (cols.has_pos) pos.insert(pos.end(), v.pos.begin(), v.pos.end());
    hashes.push_back(io::RowHash(reader.row_text()));
    out.lines.push_back(reader.line());
  }
  if (!skipped.empty()) {
    std::string list;
    for (std::size_t i = 0; i < skipped.size() && i < kMaxSkippedListed; ++i) {
      list += (i ? ", " : "") + std::to_string(skipped[i]);
    }
    if (skipped.size() > kMaxSkippedListed) list += ", ...";
    out.warnings.push_back("skipped " + Plural(skipped.size(), "row") +
                           " with an empty, malformed or non-finite cell (lines " + list + ")");
    out.meta.skipped_lines = skipped;
  }
}

// Sorts the samples by time, dropping exact duplicates (rows equal in text and time).
void Loader::Reorder() {
  const std::size_t n = out.lines.size();
  if (cols.time < 0 || time.size() != n || n < 2) return;
  const io::RowOrder order = io::OrderRows(time, hashes, out.lines, src());
  for (auto& w : order.Warnings(src())) out.warnings.push_back(w);
  out.meta.duplicate_rows_dropped = order.duplicates;
  out.meta.rows_sorted = order.sorted();
  if (order.keep.size() == n && !order.sorted()) return;
  auto pick = [&](std::vector<double>& v, std::size_t width) {
    if (v.empty()) return;
    std::vector<double> w;
    w.reserve(order.keep.size() * width);
    for (std::size_t i : order.keep) w.insert(w.end(), v.begin() + i * width, v.begin() + (i + 1) * width);
    v = std::move(w);
  };
  pick(raw, 3);
  pick(aux, cols.aux.size());
  pick(ref, 1);
  pick(time, 1);
  pick(pos, 3);
  std::vector<std::size_t> lines;
  for (std::size_t i : order.keep) lines.push_back(out.lines[i]);
  out.lines = std::move(lines);
}

void Loader::MergeTelemetry(Dataset& d, std::vector<bool>* keep) {
  const std::size_t n = out.lines.size();
  const Eigen::Index K = static_cast<Eigen::Index>(o.aux_columns.size());
  io::TimeSeriesOptions to;
  to.time_column = o.telemetry_time_column;
  to.time_units = o.time_units;
  to.time_offset = o.time_offset;
  to.skip_bad_rows = o.skip_bad_rows;
  const io::TimeSeries ts = io::ReadTimeSeries(o.telemetry_file, aux_far, to);
  for (const auto& w : ts.warnings) out.warnings.push_back(w);
  out.meta.telemetry_time_column = ts.time_column;
  out.meta.max_gap_s = o.max_gap_s;
  io::MergeOptions mo;
  mo.max_gap_s = o.max_gap_s;
  const io::MergeResult mr = io::Interpolate(ts, d.time_s, mo);
  Eigen::Index far = 0;
  for (Eigen::Index k = 0; k < K; ++k) {
    if (aux_here[static_cast<std::size_t>(k)] >= 0) continue;
    d.aux.row(k) = mr.values.row(far);
    d.aux_names[static_cast<std::size_t>(k)] = ts.names[static_cast<std::size_t>(far)];
    ++far;
  }
  if (ref_far) d.ref_nT = mr.values.row(far).transpose() * ref_scale;
  for (std::size_t i = 0; i < n; ++i) (*keep)[i] = mr.valid[i];
  const std::size_t dropped = mr.outside_span + mr.in_gap;
  if (dropped == n) {
    throw InputError("no sample remains after merging the telemetry from " + ts.source + ": " +
                         Plural(mr.outside_span, "sample") +
                         " lie outside the telemetry's time span and " +
                         Plural(mr.in_gap, "sample") + " in gaps longer than " +
                         Seconds(mr.max_gap_used_s) +
                         " (telemetry is never extrapolated; check that both files use the "
                         "same time base, or raise --max-gap)",
                     src());
  }
  if (dropped > 0) {
    out.warnings.push_back("dropped " + Plural(dropped, "sample") + " of " + std::to_string(n) +
                           " without telemetry: " + std::to_string(mr.outside_span) +
                           " outside the telemetry's time span, " + std::to_string(mr.in_gap) +
                           " in " + Plural(mr.num_gaps, "gap") + " longer than " +
                           Seconds(mr.max_gap_used_s) + " (never extrapolated)");
  }
}

void Loader::Reference(Dataset& d) {
  CalibrationMetadata& meta = out.meta;
  const std::size_t n = out.lines.size();
  switch (o.reference) {
    case ReferenceSource::kColumn:
      meta.reference_source = "column";
      meta.reference_detail = o.ref_column;
      break;
    case ReferenceSource::kConstant:
      meta.reference_source = "constant";
      meta.reference_constant_nT = o.ref_constant_nT;
      d.ref_nT = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), o.ref_constant_nT);
      break;
    case ReferenceSource::kUnknownConstant:
      meta.reference_source = "unknown-constant";
      break;
    case ReferenceSource::kModel: {
      meta.reference_source = "model";
      meta.reference_detail = o.ref_model;
      meta.reference_model = o.ref_model;
      meta.tle_file = o.tle_file;
      meta.tle_satellite = o.tle_satellite;
      if (!o.tle_file.empty()) meta.reference_detail += " along TLE " + o.tle_file;
      const field::MagneticModel model = field::MagneticModel::BuiltinOrFile(o.ref_model);
      CheckModelTimes(time_base, d.time_s, model.valid_from_year(), model.valid_to_year(),
                      model.name(), src());
      Eigen::Map<Eigen::Matrix3Xd> p(pos.data(), 3, positions ? static_cast<Eigen::Index>(n) : 0);
      Eigen::Matrix3Xd deg_km(3, 0);
      if (positions) deg_km = CheckedPositions(*positions, p, d.time_s, src());
      TleOptions tle;
      tle.file = o.tle_file;
      tle.satellite = o.tle_satellite;
      tle.max_days = o.tle_max_age_days;
      d.ref_nT = ReferenceMagnitudes(
          o.ref_model, tle, positions ? positions->kind : PositionColumns::Kind::kEcef, deg_km,
          d.time_s, src(), &out.warnings);
      break;
    }
    case ReferenceSource::kNone:
      meta.reference_source = "none";
      break;
  }
}

}  // namespace

LoadedDataset LoadDataset(const std::string& path, const DatasetOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  Loader L(path, options);
  const std::string& src = L.src();
  const auto& header = L.reader.header();
  CalibrationMetadata& meta = L.out.meta;
  meta.input_file = path == "-" ? "<stdin>" : path;
  L.ResolveColumns();
  L.ReadRows();
  if (L.out.lines.empty()) {
    throw InputError(L.skipped.empty()
                         ? "no data rows: the file has a header but no samples"
                         : "no data rows left: all " + std::to_string(L.skipped.size()) +
                               " rows were skipped for bad cells",
                     src);
  }
  L.Reorder();
  const std::size_t n = L.out.lines.size();

  // Plausibility of the unit, on the median magnitude as written in the file.
  if (options.check_units) {
    std::vector<double> mag(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double* r = &L.raw[3 * i];
      mag[i] = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]) / L.scale;
    }
    io::CheckFieldMagnitude(Median(std::move(mag)), io::ParseFieldUnit(meta.field_unit),
                            options.counts_scale_nT, src);
  }

  LoadedDataset& out = L.out;
  Dataset& d = out.data;
  d.source = src;
  d.raw_nT = Eigen::Map<Eigen::Matrix3Xd>(L.raw.data(), 3, static_cast<Eigen::Index>(n));
  if (L.cols.time >= 0) {
    d.time_s = Eigen::Map<Eigen::VectorXd>(L.time.data(), static_cast<Eigen::Index>(n));
  }
  const Eigen::Index K = static_cast<Eigen::Index>(options.aux_columns.size());
  const std::size_t k_here = L.cols.aux.size();
  d.aux.setZero(K, static_cast<Eigen::Index>(n));
  for (const auto& name : options.aux_columns) {
    const int c = L.reader.FindColumn(name);
    d.aux_names.push_back(c >= 0 ? header[static_cast<std::size_t>(c)] : name);
  }
  for (Eigen::Index k = 0, here = 0; k < K; ++k) {
    if (L.aux_here[static_cast<std::size_t>(k)] < 0) continue;
    for (std::size_t i = 0; i < n; ++i) {
      d.aux(k, static_cast<Eigen::Index>(i)) = L.aux[i * k_here + static_cast<std::size_t>(here)];
    }
    ++here;
  }
  if (L.cols.ref >= 0) {
    d.ref_nT = Eigen::Map<Eigen::VectorXd>(L.ref.data(), static_cast<Eigen::Index>(n));
  }

  std::vector<bool> keep(n, true);
  if (!options.telemetry_file.empty() && !L.aux_far.empty()) {
    L.MergeTelemetry(d, &keep);
  } else if (!L.aux_far.empty()) {
    throw std::logic_error("telemetry channel without a telemetry file");
  }
  L.Reference(d);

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
  if (options.compute_checksum && path != "-") meta.input_sha256 = io::Sha256HexOfFile(path);
  return std::move(out);
}

DatasetOptions OptionsFromCalibration(const CalibrationMetadata& m, const DatasetOptions& flags) {
  DatasetOptions o = flags;
  if (o.field_columns.empty() && m.field_columns.size() == 3) o.field_columns = m.field_columns;
  if (o.units.empty() && !m.field_unit.empty() && m.field_unit != "nT") {
    o.units = m.field_unit;
    if (m.field_unit == "counts" && !(o.counts_scale_nT > 0)) {
      o.counts_scale_nT = m.field_scale_to_nT;
    }
  }
  if (o.time_column.empty()) o.time_column = m.time_column;
  if (o.time_units.empty() && !m.time_column.empty()) o.time_units = m.time_unit;
  if (o.aux_columns.empty()) {
    o.aux_columns = m.channel_names;
    if (o.aux_units.empty()) o.aux_units = m.channel_units;
  }
  if (o.aux_units.size() != o.aux_columns.size()) o.aux_units.clear();
  if (o.telemetry_time_column.empty()) o.telemetry_time_column = m.telemetry_time_column;
  if (o.max_gap_s == 0.0) o.max_gap_s = m.max_gap_s;
  if (o.reference == ReferenceSource::kNone) {
    if (m.reference_source == "column" && !m.reference_detail.empty()) {
      o.reference = ReferenceSource::kColumn;
      o.ref_column = m.reference_detail;
    } else if (m.reference_source == "constant") {
      o.reference = ReferenceSource::kConstant;
      o.ref_constant_nT = m.reference_constant_nT;
    } else if (m.reference_source == "unknown-constant") {
      o.reference = ReferenceSource::kUnknownConstant;
    } else if (m.reference_source == "model" && !m.reference_model.empty()) {
      o.reference = ReferenceSource::kModel;
      o.ref_model = m.reference_model;
      if (o.tle_file.empty()) o.tle_file = m.tle_file;
      if (o.tle_satellite.empty()) o.tle_satellite = m.tle_satellite;
    }
  }
  if (o.reference == ReferenceSource::kModel && o.tle_file.empty()) {
    if (o.position_columns.empty()) o.position_columns = m.position_columns;
    if (o.position_units.empty()) o.position_units = m.position_units;
  }
  return o;
}

}  // namespace magcal::workflow
