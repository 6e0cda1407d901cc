#include "magcal/workflow/dataset/dataset_reader.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "dataset/column_resolution.h"
#include "magcal/core/attitude.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/huge_pages.h"
#include "magcal/core/statistics.h"
#include "magcal/field/magnetic_model.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/flight_log.h"
#include "magcal/io/row_order.h"
#include "magcal/io/sha256.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/time_column.h"
#include "magcal/io/units.h"
#include "magcal/workflow/dataset/attitude_reference.h"
#include "magcal/workflow/dataset/log_dataset.h"
#include "magcal/workflow/dataset/reference_model.h"
#include "spaced_median.h"

namespace magcal::workflow {
namespace {

using detail::MedianOfSpaced;

/// Makes a series of angles continuous (steps of more than half a turn are taken as wraps), so
/// that interpolation does not cross the whole circle at ±180°.
void UnwrapAngles(Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> a, double turn) {
  for (Eigen::Index i = 1; i < a.size(); ++i) {
    a[i] -= turn * std::round((a[i] - a[i - 1]) / turn);
  }
}

/// Angles back into [−half turn, half turn).
void WrapAngles(Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> a, double turn) {
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (std::isfinite(a[i])) a[i] -= turn * std::floor(a[i] / turn + 0.5);
  }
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
  std::vector<int> att;  // the four attitude columns, or none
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
                std::to_string(aux_columns.size()) + "), got " + std::to_string(aux_units.size()));
  }
  if (!(std::isfinite(max_gap_s) && max_gap_s >= 0)) return fail("--max-gap must be >= 0");
  if (log_instance < 0) return fail("--log-instance must be >= 0");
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
    case ReferenceSource::kSimulated:
      return fail("a simulated reference is a simulation's own field, not a way to read data");
    default:
      break;
  }
  if (!attitude_columns.empty()) {
    if (attitude_columns.size() != 4) {
      return fail("--attitude-columns needs exactly four names (the quaternion)");
    }
    if (reference != ReferenceSource::kModel) {
      return fail(
          "attitude columns need a field model reference (--ref-model) for the "
          "reference vectors");
    }
    try {
      ParseAttitudeConvention(attitude_convention);
      ParseAttitudeFrame(attitude_frame);
    } catch (const InputError& e) {
      return fail(e.message());
    }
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
  std::string path;
  io::CsvReader reader;
  LoadedDataset out;
  RowColumns cols;
  double scale = 1.0, ref_scale = 1.0;
  bool ref_far = false, time_optional = false;
  std::vector<std::string> aux_far;
  std::vector<int> aux_here;  // per channel: column in this file or -1
  std::unique_ptr<PositionColumns> positions;
  bool positions_far = false;  // the positions are in the telemetry file (after ref in aux_far)
  io::TimeBase time_base;
  // The columns read, per sample (filled by Read, reordered by Reorder).
  Eigen::MatrixXd aux_read;  // k_here x N
  Eigen::VectorXd ref, time;
  Eigen::Matrix3Xd raw, pos;
  Eigen::Matrix4Xd att;              // attitude columns as read (file order)
  std::vector<std::size_t> skipped;  // lines of skipped rows

  Loader(const std::string& p, const DatasetOptions& options, const io::CsvOptions& csv)
      : o(options), path(p), reader(p, csv) {}
  const std::string& src() const { return reader.source(); }

  void ResolveColumns();
  void ResolvePositions();
  std::vector<io::CsvColumn> Wanted() const;
  io::CsvColumns ReadSkippingBadRows(const std::vector<io::CsvColumn>& want);
  class SampleSink;
  void Read();
  void Reorder();
  void MergeTelemetry(Dataset& d, std::vector<bool>* keep);
  void Reference(Dataset& d);
  void Attitude(const TleOptions& tle, const Eigen::Matrix3Xd& deg_km,
                const Eigen::VectorXd& unix_s);
};

// The attitude as q_ref_from_body and the model's field vectors in its frame.
void Loader::Attitude(const TleOptions& tle, const Eigen::Matrix3Xd& deg_km,
                      const Eigen::VectorXd& unix_s) {
  const AttitudeConvention conv = ParseAttitudeConvention(o.attitude_convention);
  const AttitudeFrame frame = ParseAttitudeFrame(o.attitude_frame);
  AttitudeReference& a = out.attitude;
  a.convention = ToString(conv);
  a.frame = std::string(ToString(frame));
  a.q_ref_from_body.resize(4, att.cols());
  for (Eigen::Index i = 0; i < att.cols(); ++i) {
    const double norm = att.col(i).norm();
    if (!(std::abs(norm - 1.0) < 1e-3)) {
      throw InputError("the attitude quaternion has norm " + std::to_string(norm) +
                           " (a unit quaternion is expected: check --attitude-columns)",
                       src(), out.lines[static_cast<std::size_t>(i)], o.attitude_columns[0]);
    }
    const Eigen::Quaterniond q = ReferenceFromBody(att.col(i), conv);
    a.q_ref_from_body.col(i) << q.w(), q.x(), q.y(), q.z();
  }
  a.b_ref_nT =
      ReferenceVectors(o.ref_model, tle, positions ? positions->kind : PositionColumns::Kind::kEcef,
                       deg_km, unix_s, frame, src(), nullptr);
}

void Loader::ResolveColumns() {
  const auto& header = reader.header();
  CalibrationMetadata& meta = out.meta;
  const detail::FieldColumns field = detail::ResolveFieldColumns(header, o, src());
  cols.field = field.index;
  meta.field_columns = field.names;
  meta.field_unit = field.unit;
  scale = field.scale_to_nT;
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
    // ISO 8601 cells are absolute UTC: no unit, no offset. The first data row tells (a peek
    // with a second reader; stdin is taken as numeric).
    if (path != "-") {
      io::CsvReader peek(path, io::CsvOptions::Peek());
      double v = 0.0;
      if (peek.Next() && !io::ParseFiniteDouble(peek.field(cols.time), &v)) {
        time_base.saw_iso = true;
        time_base.seconds_per_unit = 1.0;
        if (time_base.has_offset) {
          out.warnings.push_back("--time-offset ignored: the times are ISO 8601 UTC");
          time_base.has_offset = false;
          time_base.offset_s = 0.0;
        }
      }
    }
    time_base.saw_number = !time_base.saw_iso;
    meta.time_column = header[static_cast<std::size_t>(cols.time)];
    meta.time_unit = time_base.unit;
    meta.time_offset = o.time_offset;
  }

  detail::ChannelColumns channels = detail::ResolveChannelColumns(
      reader, o.aux_columns, !o.telemetry_file.empty(), "telemetry channel");
  aux_here = std::move(channels.here);
  aux_far = std::move(channels.far);
  for (std::size_t k = 0; k < o.aux_columns.size(); ++k) {
    const std::string& name = o.aux_columns[k];
    const int c = aux_here[k];
    if (c >= 0) cols.aux.push_back(c);
    const std::string& column = c >= 0 ? header[static_cast<std::size_t>(c)] : name;
    meta.channel_units.push_back(io::ResolveChannelUnit(
        column, o.aux_units.empty() ? std::string() : o.aux_units[k], src()));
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
      throw InputError("the reference column is in counts: name its unit (e.g. bref_nT)", src(), 0,
                       o.ref_column);
    }
  }
  if (o.reference == ReferenceSource::kModel && o.tle_file.empty()) ResolvePositions();
  for (const std::string& name : o.attitude_columns) {
    cols.att.push_back(reader.RequireColumn(name, "attitude quaternion"));
  }
}

// The position columns of a model reference: in the magnetometer file, else in the telemetry
// file (merged by time like the channels; the same names and unit rules).
void Loader::ResolvePositions() {
  const auto& header = reader.header();
  try {
    positions = std::make_unique<PositionColumns>(
        FindPositionColumns(header, o.position_columns, o.position_units, src()));
    cols.pos = positions->index;
    cols.has_pos = true;
  } catch (const InputError& here) {
    if (o.telemetry_file.empty()) throw;
    io::CsvReader tel(o.telemetry_file, io::CsvOptions::Peek());
    try {
      positions = std::make_unique<PositionColumns>(
          FindPositionColumns(tel.header(), o.position_columns, o.position_units, tel.source()));
    } catch (const InputError&) {
      throw InputError(here.message() + " (nor in the telemetry file " + tel.source() + ")",
                       here.file(), here.line(), here.column());
    }
    positions_far = true;
    for (const std::string& name : positions->names) aux_far.push_back(name);
  }
  out.meta.position_columns.assign(positions->names.begin(), positions->names.end());
  out.meta.position_units = positions->UnitsText();
}

std::vector<io::CsvColumn> Loader::Wanted() const {
  std::vector<io::CsvColumn> want;
  for (int c : cols.field) want.push_back({c, false, scale, false});
  for (int c : cols.aux) want.push_back({c, false, 1.0, false});
  if (cols.ref >= 0) want.push_back({cols.ref, false, ref_scale, false});
  if (cols.time >= 0) want.push_back({cols.time, true, time_base.seconds_per_unit, time_optional});
  if (cols.has_pos) {
    for (int c : cols.pos) want.push_back({c, false, 1.0, false});
  }
  for (int c : cols.att) want.push_back({c, false, 1.0, false});
  return want;
}

// The slow path for --skip-bad-rows: row by row, a row with a bad cell skipped and its line kept.
io::CsvColumns Loader::ReadSkippingBadRows(const std::vector<io::CsvColumn>& want) {
  io::CsvColumns t;
  t.width = want.size();
  t.dropped.assign(want.size(), std::string());
  t.blocks.emplace_back();
  io::CsvBlock& b = t.blocks.back();
  std::vector<double> row(want.size());
  while (reader.Next()) {
    try {
      for (std::size_t k = 0; k < want.size(); ++k) {
        const io::CsvColumn& c = want[k];
        row[k] = (c.time ? reader.TimeSeconds(c.column) : reader.Number(c.column)) * c.scale;
      }
    } catch (const InputError& e) {
      skipped.push_back(reader.line());
      if (skipped.size() <= 3) out.warnings.push_back("skipped: " + std::string(e.what()));
      continue;
    }
    b.values.insert(b.values.end(), row.begin(), row.end());
    b.lines.push_back(reader.line());
    ++b.rows;
  }
  t.rows = b.rows;
  return t;
}

// Moves each block of rows, as the reader parses it, into the per-sample arrays, which grow by
// reallocation (glibc moves a large allocation's pages with mremap: no copy) to an estimate
// from the bytes per row so far, and are cut to the rows read at the end. One block is held at
// a time, so the peak is the arrays plus a block, not the blocks and the arrays at once.
class Loader::SampleSink {
 public:
  explicit SampleSink(Loader& l) : L(l) {
    time_at = 3 + L.cols.aux.size() + (L.cols.ref >= 0 ? 1 : 0);
    pos_at = time_at + (L.cols.time >= 0 ? 1 : 0);
    att_at = pos_at + (L.cols.has_pos ? 3 : 0);
    k_here = L.cols.aux.size();
  }

  void Add(io::CsvBlock&& b) {
    bytes += b.text_bytes;
    if (n + static_cast<Eigen::Index>(b.rows) > capacity) Grow(b.rows);
    // Fresh pages, written once: mapped in at once instead of a page fault per 4 KiB.
    Populate(L.raw, b.rows);
    Populate(L.aux_read, b.rows);
    Populate(L.ref, b.rows);
    Populate(L.time, b.rows);
    Populate(L.pos, b.rows);
    Populate(L.att, b.rows);
    const std::size_t w = width(b);
    for (std::size_t r = 0; r < b.rows; ++r, ++n) {
      const double* v = b.values.data() + r * w;
      for (int a = 0; a < 3; ++a) L.raw(a, n) = v[a];
      for (std::size_t a = 0; a < k_here; ++a)
        L.aux_read(static_cast<Eigen::Index>(a), n) = v[3 + a];
      if (L.cols.ref >= 0) L.ref[n] = v[3 + k_here];
      if (L.cols.time >= 0) L.time[n] = v[time_at] + L.time_base.offset_s;
      if (L.cols.has_pos) {
        for (int a = 0; a < 3; ++a) L.pos(a, n) = v[pos_at + static_cast<std::size_t>(a)];
      }
      if (!L.cols.att.empty()) {
        for (int a = 0; a < 4; ++a) L.att(a, n) = v[att_at + static_cast<std::size_t>(a)];
      }
    }
    L.out.lines.Append(b.lines.begin(), b.lines.end());
  }  // `b` is left to the reader, which reuses its memory for the next rows

  // Cuts the arrays to the rows read.
  void Finish() { Resize(n); }

 private:
  std::size_t width(const io::CsvBlock& b) const { return b.rows ? b.values.size() / b.rows : 0; }

  void Grow(std::size_t more) {
    const Eigen::Index need = n + static_cast<Eigen::Index>(more);
    Eigen::Index next = std::max<Eigen::Index>(need, capacity + capacity / 2);
    const std::size_t total = L.reader.input_size();
    if (total > bytes && bytes > 0) {
      // The rest of the file at the bytes per row so far, with 2% to spare.
      const double per_row = static_cast<double>(bytes) / static_cast<double>(need);
      const double rest = static_cast<double>(total - bytes) / per_row;
      next = std::max(need, need + static_cast<Eigen::Index>(rest * 1.02) + 64);
    }
    Resize(next);
    AdviseHugePagesFor(L.raw);
    AdviseHugePagesFor(L.aux_read);
    AdviseHugePagesFor(L.ref);
    AdviseHugePagesFor(L.time);
    AdviseHugePagesFor(L.pos);
    AdviseHugePagesFor(L.att);
  }

  void Resize(Eigen::Index c) {
    capacity = c;
    L.raw.conservativeResize(Eigen::NoChange, c);
    L.aux_read.conservativeResize(static_cast<Eigen::Index>(k_here), c);
    if (L.cols.ref >= 0) L.ref.conservativeResize(c);
    if (L.cols.time >= 0) L.time.conservativeResize(c);
    L.pos.conservativeResize(Eigen::NoChange, L.cols.has_pos ? c : 0);
    L.att.conservativeResize(Eigen::NoChange, L.cols.att.empty() ? 0 : c);
  }

  template <class Array>
  void Populate(Array& a, std::size_t rows) {
    const Eigen::Index per_sample = capacity > 0 ? a.size() / capacity : 0;
    PopulatePages(a.data() + n * per_sample,
                  rows * static_cast<std::size_t>(per_sample) * sizeof(double));
  }

  Loader& L;
  std::size_t time_at = 0, pos_at = 0, att_at = 0, k_here = 0;
  Eigen::Index n = 0, capacity = 0;
  std::size_t bytes = 0;  // of text in the blocks so far
};

// Reads the columns (in parallel unless bad rows are skipped) into the per-sample arrays.
void Loader::Read() {
  const std::vector<io::CsvColumn> want = Wanted();
  SampleSink sink(*this);
  io::CsvColumns table;
  if (o.skip_bad_rows) {
    table = ReadSkippingBadRows(want);
    for (io::CsvBlock& b : table.blocks) sink.Add(std::move(b));
  } else {
    try {
      table = reader.ReadColumnBlocks(
          want, [&sink](io::CsvBlock&& b) { sink.Add(std::move(b)); }, o.progress);
    } catch (const InputError& e) {
      throw InputError(e.message() + " (--skip-bad-rows skips such rows, reporting them)", e.file(),
                       e.line(), e.column());
    }
  }
  sink.Finish();
  if (o.compute_checksum && path != "-") out.meta.input_sha256 = reader.Sha256Hex();
  const std::size_t time_at = 3 + cols.aux.size() + (cols.ref >= 0 ? 1 : 0);
  bool has_time = cols.time >= 0;
  if (has_time && !table.dropped[time_at].empty()) {
    out.warnings.push_back("times ignored (not needed): " + table.dropped[time_at]);
    has_time = false;
    out.meta.time_column.clear();
    time.resize(0);
  }
  if (!has_time) cols.time = -1;
  if (!skipped.empty()) {
    constexpr std::size_t kMaxListed = 50;
    std::string list;
    for (std::size_t j = 0; j < skipped.size() && j < kMaxListed; ++j) {
      list += (j ? ", " : "") + std::to_string(skipped[j]);
    }
    if (skipped.size() > kMaxListed) list += ", ...";
    out.warnings.push_back("skipped " + Plural(skipped.size(), "row") +
                           " with an empty, malformed or non-finite cell (lines " + list + ")");
    out.meta.skipped_lines = skipped;
  }
}

// Sorts the samples by time, dropping exact duplicates (rows equal in time and every value read).
void Loader::Reorder() {
  const std::size_t n = out.lines.size();
  if (cols.time < 0 || n < 2) return;
  // Rows at the same time are exact duplicates when every value read is equal.
  const auto same_row = [&](std::size_t a, std::size_t b) {
    const auto ia = static_cast<Eigen::Index>(a), ib = static_cast<Eigen::Index>(b);
    return raw.col(ia) == raw.col(ib) && aux_read.col(ia) == aux_read.col(ib) &&
           (ref.size() == 0 || ref[ia] == ref[ib]) &&
           (pos.cols() == 0 || pos.col(ia) == pos.col(ib)) &&
           (att.cols() == 0 || att.col(ia) == att.col(ib));
  };
  const io::RowOrder order =
      io::OrderRows(std::span<const double>(time.data(), static_cast<std::size_t>(time.size())),
                    same_row, out.lines, src());
  for (auto& w : order.Warnings(src())) out.warnings.push_back(w);
  out.meta.duplicate_rows_dropped = order.duplicates;
  out.meta.rows_sorted = order.sorted();
  if (order.unchanged || (order.keep.size() == n && !order.sorted())) return;
  std::vector<Eigen::Index> idx(order.keep.begin(), order.keep.end());
  raw = Eigen::Matrix3Xd(raw(Eigen::all, idx));
  aux_read = Eigen::MatrixXd(aux_read(Eigen::all, idx));
  if (ref.size()) ref = Eigen::VectorXd(ref(idx));
  time = Eigen::VectorXd(time(idx));
  if (pos.cols()) pos = Eigen::Matrix3Xd(pos(Eigen::all, idx));
  if (att.cols()) att = Eigen::Matrix4Xd(att(Eigen::all, idx));
  out.lines = out.lines.Select(order.keep);
}

void Loader::MergeTelemetry(Dataset& d, std::vector<bool>* keep) {
  const std::size_t n = out.lines.size();
  const Eigen::Index K = static_cast<Eigen::Index>(o.aux_columns.size());
  io::TimeSeries ts = io::ReadTimeSeries(o.telemetry_file, aux_far,
                                         detail::TelemetryReadOptions(o, o.telemetry_time_column));
  const Eigen::Index pos_row = static_cast<Eigen::Index>(aux_far.size()) - 3;
  const bool geodetic = positions_far && positions->kind == PositionColumns::Kind::kGeodetic;
  const double turn = geodetic ? 360.0 / positions->deg_per_angle_unit : 0.0;  // in its unit
  if (geodetic) UnwrapAngles(ts.values.row(pos_row + 1), turn);  // across ±180° of longitude
  for (const auto& w : ts.warnings) out.warnings.push_back(w);
  out.meta.telemetry_time_column = ts.time_column;
  out.meta.max_gap_s = o.max_gap_s;
  io::MergeOptions mo;
  mo.max_gap_s = o.max_gap_s;
  const io::MergeResult mr = io::Interpolate(ts, d.time_s, mo);
  Eigen::Index far = 0;
  for (Eigen::Index k = 0; k < K; ++k) {
    if (aux_here[static_cast<std::size_t>(k)] >= 0) continue;
    const std::size_t f = static_cast<std::size_t>(far);
    d.aux.row(k) = mr.values.row(far);
    d.aux_names[static_cast<std::size_t>(k)] = ts.names[f];
    // The unit is the telemetry column's ("i_px" found "i_px_A"), checked against --aux-units.
    out.meta.channel_units[static_cast<std::size_t>(k)] = io::ResolveChannelUnit(
        ts.columns[f],
        o.aux_units.empty() ? std::string() : o.aux_units[static_cast<std::size_t>(k)], ts.source);
    ++far;
  }
  if (ref_far) {
    // Likewise the reference's unit, when only the telemetry column names it ("bref_uT").
    const auto unit = io::UnitFromColumnName(ts.columns[static_cast<std::size_t>(far)]);
    if (!io::UnitFromColumnName(o.ref_column) && unit) {
      ref_scale = io::NanoteslaPerUnit(*unit, o.counts_scale_nT);
    }
    d.ref_nT = mr.values.row(far).transpose() * ref_scale;
  }
  for (std::size_t i = 0; i < n; ++i) (*keep)[i] = mr.valid[i];
  if (positions_far) {
    pos = mr.values.middleRows(pos_row, 3);
    if (geodetic) WrapAngles(pos.row(1), turn);
    // Samples without telemetry are dropped later; give them a valid position meanwhile.
    const auto first = std::find(mr.valid.begin(), mr.valid.end(), true);
    const Eigen::Index f = first - mr.valid.begin();
    for (std::size_t i = 0; i < n && first != mr.valid.end(); ++i) {
      if (!mr.valid[i]) pos.col(static_cast<Eigen::Index>(i)) = pos.col(f);
    }
  }
  const std::size_t dropped = mr.outside_span + mr.in_gap;
  if (dropped == n) {
    throw InputError(
        "no sample remains after merging the telemetry from " + ts.source + ": " +
            Plural(mr.outside_span, "sample") + " lie outside the telemetry's time span and " +
            Plural(mr.in_gap, "sample") + " in gaps longer than " + Seconds(mr.max_gap_used_s) +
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
      meta.reference_source = ReferenceSource::kColumn;
      meta.reference_detail = o.ref_column;
      break;
    case ReferenceSource::kConstant:
      meta.reference_source = ReferenceSource::kConstant;
      meta.reference_constant_nT = o.ref_constant_nT;
      d.ref_nT = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), o.ref_constant_nT);
      break;
    case ReferenceSource::kUnknownConstant:
      meta.reference_source = ReferenceSource::kUnknownConstant;
      break;
    case ReferenceSource::kModel: {
      meta.reference_source = ReferenceSource::kModel;
      meta.reference_detail = o.ref_model;
      meta.reference_model = o.ref_model;
      meta.tle_file = o.tle_file;
      meta.tle_satellite = o.tle_satellite;
      if (!o.tle_file.empty()) meta.reference_detail += " along TLE " + o.tle_file;
      const field::MagneticModel model = field::MagneticModel::BuiltinOrFile(o.ref_model);
      CheckModelTimes(time_base, d.time_s, model.valid_from_year(), model.valid_to_year(),
                      model.name(), src());
      Eigen::Matrix3Xd deg_km(3, 0);
      if (positions) deg_km = CheckedPositions(*positions, pos, d.time_s, src());
      TleOptions tle;
      tle.file = o.tle_file;
      tle.satellite = o.tle_satellite;
      tle.max_days = o.tle_max_age_days;
      d.ref_nT = ReferenceMagnitudes(o.ref_model, tle,
                                     positions ? positions->kind : PositionColumns::Kind::kEcef,
                                     deg_km, d.time_s, src(), &out.warnings);
      if (att.cols() > 0) Attitude(tle, deg_km, d.time_s);
      break;
    }
    case ReferenceSource::kNone:
      meta.reference_source = ReferenceSource::kNone;
      break;
    case ReferenceSource::kSimulated:  // refused by DatasetOptions::IsValid
      throw std::logic_error("LoadDataset with a simulated reference");
  }
}

/// Refuses a column or constant reference whose median is not an Earth-like field in nT: the
/// unit of an unsuffixed column is taken to be the field's, and a µT column read as nT (or a
/// constant given in µT) would otherwise be fitted into scale factors of ~1000.
}  // namespace

namespace {

/// Numbers read as seconds only by default (no unit in the name, no --time-units) whose median
/// step is over an hour are another unit: PX4's ulog2csv writes `timestamp` in µs since boot,
/// many loggers ms or ns. Refused naming the unit the step suggests (a magnetometer log is
/// sampled at 0.01..1000 Hz).
void CheckAssumedSeconds(const io::TimeBase& base, const std::string& column,
                         const Eigen::VectorXd& t, const std::string& src) {
  if (!base.unit_assumed || base.saw_iso) return;
  std::vector<double> steps;
  const Eigen::Index stride = std::max<Eigen::Index>(1, t.size() >> 14);
  for (Eigen::Index i = stride; i < t.size(); i += stride) {
    const double dt = (t[i] - t[i - stride]) / static_cast<double>(stride);
    if (dt > 0) steps.push_back(dt);
  }
  const double step = Median(std::move(steps));
  if (!(step > 3600.0)) return;
  // The first unit that puts the step at 10 s or less (a magnetometer at 0.1 Hz or faster).
  const char* unit = step <= 1e4 ? "ms" : step <= 1e7 ? "us" : "ns";
  throw InputError("the time column '" + column + "' has no unit and advances by a median " +
                       FormatSignificant(step, 4) + " per sample: read as seconds that is " +
                       FormatSignificant(step / 3600.0, 3) + " h between samples. It is probably " +
                       unit +
                       " (PX4's ulog2csv writes 'timestamp' in us since boot): give --time-units " +
                       unit + " (and --time-offset for UTC), or name the column with its unit",
                   src);
}

}  // namespace

void CheckReferenceUnit(const DatasetOptions& o, double typical_nT, const std::string& src) {
  if (o.reference == ReferenceSource::kConstant) {
    io::CheckReferenceMagnitude(o.ref_constant_nT, "--ref-constant",
                                "give --ref-constant in nT (48 uT is 48000)", src);
  } else if (o.reference == ReferenceSource::kColumn) {
    const std::string base = io::StripUnitSuffix(o.ref_column);
    io::CheckReferenceMagnitude(
        typical_nT, "the reference column '" + o.ref_column + "'",
        io::UnitFromColumnName(o.ref_column)
            ? "check the column's unit suffix, or pass --no-unit-check for a weak field"
            : "the column has no unit, so it was read in the field's unit: name it with its "
              "unit (" +
                  base + "_nT, " + base + "_uT)",
        src);
  }
}

void CheckReferenceUnit(const DatasetOptions& o, const DatasetView& d, const std::string& src) {
  if (o.reference != ReferenceSource::kColumn || d.ref_nT.size() == 0) {
    CheckReferenceUnit(o, 0.0, src);
    return;
  }
  const double median =
      MedianOfSpaced(static_cast<std::size_t>(d.ref_nT.size()),
                     [&](std::size_t j) { return d.ref_nT[static_cast<Eigen::Index>(j)]; });
  CheckReferenceUnit(o, median, src);
}

namespace {

/// A channel declared a fraction (1, %) whose values exceed it by half is in another unit: a
/// throttle logged 0..1000 or 0..100 declared 0..1 would export a compensation 1000 or 100
/// times too small.
void CheckChannelRanges(const LoadedDataset& d) {
  const std::vector<std::string>& units = d.meta.channel_units;
  for (int k = 0; k < d.data.num_channels() && static_cast<std::size_t>(k) < units.size(); ++k) {
    const auto info = io::LookupUnit(units[static_cast<std::size_t>(k)]);
    if (!info || info->quantity != io::Quantity::kFraction || d.data.size() == 0) continue;
    const double full = 1.0 / info->to_base;  // 1 for "1", 100 for "%"
    const double top = d.data.aux.row(k).cwiseAbs().maxCoeff();
    if (top <= 1.5 * full) continue;
    throw InputError("channel '" + d.data.aux_names[static_cast<std::size_t>(k)] +
                         "' is declared " + std::string(info->symbol) +
                         " (a fraction, full scale " + FormatSignificant(full, 3) +
                         ") but reaches " + FormatSignificant(top, 4) +
                         ": it is in another unit (a throttle logged 0..1000 or 0..100?); declare "
                         "the unit it is in with --aux-units (e.g. % for 0..100), or scale it",
                     d.data.source);
  }
}

LoadedDataset LoadCsvDataset(const std::string& path, const DatasetOptions& options);

}  // namespace

LoadedDataset LoadDataset(const std::string& path, const DatasetOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const bool log = io::DetectLogFile(path) != io::LogFormat::kUnknown;
  LoadedDataset out = log ? LoadLogDataset(path, options) : LoadCsvDataset(path, options);
  if (options.check_units) {
    if (log) CheckReferenceUnit(options, out.data, out.data.source);  // the CSV reader's own
    CheckChannelRanges(out);
  }
  return out;
}

namespace {

LoadedDataset LoadCsvDataset(const std::string& path, const DatasetOptions& options) {
  io::CsvOptions csv;
  csv.compute_sha256 = options.compute_checksum && path != "-";
  Loader L(path, options, csv);
  const std::string& src = L.src();
  const auto& header = L.reader.header();
  L.out.meta.input_file = path == "-" ? "<stdin>" : path;
  L.ResolveColumns();
  L.Read();
  if (L.out.lines.empty()) {
    throw InputError(L.skipped.empty()
                         ? "no data rows: the file has a header but no samples"
                         : "no data rows left: all " + std::to_string(L.skipped.size()) +
                               " rows were skipped for bad cells",
                     src);
  }
  L.Reorder();
  const std::size_t n = L.out.lines.size();
  LoadedDataset& out = L.out;
  CalibrationMetadata& meta = out.meta;

  // Plausibility of the unit, on the median magnitude as written in the file.
  if (options.check_units) {
    const double median = MedianOfSpaced(
        n, [&](std::size_t j) { return L.raw.col(static_cast<Eigen::Index>(j)).norm() / L.scale; });
    io::CheckFieldMagnitude(median, meta.field_unit, options.counts_scale_nT, src);
  }

  Dataset& d = out.data;
  d.source = src;
  d.raw_nT = std::move(L.raw);
  if (L.cols.time >= 0) d.time_s = std::move(L.time);
  if (d.time_s.size() > 1) CheckAssumedSeconds(L.time_base, meta.time_column, d.time_s, src);
  const Eigen::Index K = static_cast<Eigen::Index>(options.aux_columns.size());
  const Eigen::Index N = static_cast<Eigen::Index>(n);
  // Every channel read from this file: its rows are already in the order asked for.
  const bool all_here =
      std::all_of(L.aux_here.begin(), L.aux_here.end(), [](int c) { return c >= 0; });
  if (all_here) {
    d.aux = std::move(L.aux_read);
  } else {
    d.aux.setZero(K, N);
  }
  for (Eigen::Index k = 0, here = 0; k < K; ++k) {
    const int c = L.aux_here[static_cast<std::size_t>(k)];
    // The column's name as written, unless --aux named it without its unit ("i_px" for
    // "i_px_A"): then the name given.
    const std::string& given = options.aux_columns[static_cast<std::size_t>(k)];
    d.aux_names.push_back(c >= 0 && io::FindName({header[static_cast<std::size_t>(c)]}, given) == 0
                              ? header[static_cast<std::size_t>(c)]
                              : given);
    if (c >= 0 && !all_here) d.aux.row(k) = L.aux_read.row(here++);
  }
  L.aux_read.resize(0, 0);
  if (L.cols.ref >= 0) d.ref_nT = std::move(L.ref);

  std::vector<bool> keep(n, true);
  if (!options.telemetry_file.empty() && !L.aux_far.empty()) {
    L.MergeTelemetry(d, &keep);
  } else if (!L.aux_far.empty()) {
    throw std::logic_error("telemetry channel without a telemetry file");
  }
  L.Reference(d);
  if (options.check_units) CheckReferenceUnit(options, d, src);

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
    if (out.attitude.size() > 0) {
      out.attitude.q_ref_from_body =
          Eigen::Matrix4Xd(out.attitude.q_ref_from_body(Eigen::all, idx));
      out.attitude.b_ref_nT = Eigen::Matrix3Xd(out.attitude.b_ref_nT(Eigen::all, idx));
    }
    out.lines = out.lines.Select(idx);
    d = std::move(s);
  }

  // Non-finite values were refused by the reader; this checks the assembled set (e.g. a model).
  d.Validate();
  meta.channel_names = d.aux_names;
  return std::move(out);
}

}  // namespace

DatasetOptions OptionsFromCalibration(const CalibrationMetadata& m, const DatasetOptions& flags) {
  DatasetOptions o = flags;
  // The field columns are detected again (a flight log records topic.field labels, not column
  // names); their unit is reused when neither the columns nor the unit are given.
  if (o.field_columns.empty() && o.units.empty() && m.field_unit != io::FieldUnit::kNanotesla) {
    o.units = std::string(io::ToString(m.field_unit));
    if (m.field_unit == io::FieldUnit::kCounts && !(o.counts_scale_nT > 0)) {
      o.counts_scale_nT = m.field_scale_to_nT;
    }
  }
  if (o.time_column.empty()) o.time_column = m.time_column;
  if (o.time_units.empty() && !m.time_column.empty()) o.time_units = m.time_unit;
  // A flight log's magnetometer: the same topic and instance (the default instance 0 gives way
  // to the recorded one, so that an instance-2 calibration is validated on instance 2).
  if (m.log_instance >= 0) {
    if (o.log_topic.empty()) o.log_topic = m.log_topic;
    if (o.log_instance == 0) o.log_instance = m.log_instance;
    o.log_as_logged = o.log_as_logged || m.log_as_logged;
  }
  if (o.aux_columns.empty()) {
    o.aux_columns = m.channel_names;
    if (o.aux_units.empty()) o.aux_units = m.channel_units;
  }
  if (o.aux_units.size() != o.aux_columns.size()) o.aux_units.clear();
  if (o.telemetry_time_column.empty()) o.telemetry_time_column = m.telemetry_time_column;
  if (o.max_gap_s == 0.0) o.max_gap_s = m.max_gap_s;
  if (o.reference == ReferenceSource::kNone) {
    if (m.reference_source == ReferenceSource::kColumn && !m.reference_detail.empty()) {
      o.reference = ReferenceSource::kColumn;
      o.ref_column = m.reference_detail;
    } else if (m.reference_source == ReferenceSource::kConstant) {
      o.reference = ReferenceSource::kConstant;
      o.ref_constant_nT = m.reference_constant_nT;
    } else if (m.reference_source == ReferenceSource::kUnknownConstant) {
      o.reference = ReferenceSource::kUnknownConstant;
    } else if (m.reference_source == ReferenceSource::kModel && !m.reference_model.empty()) {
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
