#pragma once
// One row of `magcal apply`: read the raw field and channels, correct, append the output line.
// Written once for any row source with CsvReader's row interface (Number, TimeSeconds, field,
// Fail, row_text): the reader itself (row by row) or an io::CsvRowCursor over a part of a
// block (the chunked path, apply_chunks.cpp), so both paths give the same bytes and errors.
// Internal to magcal_workflow.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/csv_reader.h"
#include "magcal/io/fixed_number.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/time_column.h"
#include "magcal/io/units.h"
#include "magcal/realtime/corrector.h"
#include "magcal/workflow/apply/apply.h"
#include "magcal/workflow/apply/level_terms.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow::detail {

/// The unit check looks at the median raw |B| of this many first rows.
constexpr std::size_t kCheckRows = 1000;

/// A time cell of the current row as seconds in `base` (as io::TimeBase::Read, without
/// recording what it saw, so threads may share the base).
template <class Row>
double ReadTime(const io::TimeBase& base, const Row& row, int column) {
  double t = 0.0;
  if (base.NumericSeconds(row.field(column), &t)) return t;
  return row.TimeSeconds(column);
}

/// The correction of each row: one model, or the bin's model of a binned calibration chosen by
/// the row's time or bin column (rows outside every bin are refused, never extrapolated), and
/// the bias drift. Read-only once built: threads share it.
class RowCorrection {
 public:
  RowCorrection(const CalibrationFile& cal, const FitResult& level, const SensorModel& model,
                const io::CsvReader& in, const ApplyOptions& options);
  /// The header columns a row's correction reads (bin column, time columns).
  void AddColumns(std::vector<int>* columns) const;

  /// The bias drift at the row's time, ḃ·(t − t₀)/86400 (nT; zero without a drift): raw minus
  /// it is corrected with the bias b₀ of t₀.
  template <class Row>
  Eigen::Vector3d Drift(const Row& row) const {
    if (drift_column_ < 0) return Eigen::Vector3d::Zero();
    const double t = ReadTime(drift_time_base_, row, drift_column_);
    return drift_nT_per_day_ * ((t - drift_t0_s_) / 86400.0);
  }
  /// b (nT) = the correction of `raw` (nT) with channels `u` under the row's model.
  template <class Row>
  void Correct(const Row& row, const Eigen::Vector3d& raw, const Eigen::VectorXd& u,
               Eigen::Vector3d* b) const {
    std::size_t j = 0;
    if (bins_) j = BinOf(row);
    if (!correctors_.empty()) {
      correctors_[j]->Correct(raw.data(), u.data(), b->data());
    } else {
      *b = models_[j].Correct(raw, u);
    }
  }

 private:
  template <class Row>
  std::size_t BinOf(const Row& row) const {
    const double key = by_column_ ? row.Number(column_) : ReadTime(time_base_, row, column_);
    const int found = bins_->Find(key);
    if (found < 0) {
      row.Fail(column_,
               (by_column_ ? "value " + std::to_string(key) : "time " + FormatIso8601Utc(key)) +
                   " is in no bin of the binned calibration (" + bins_->Describe() +
                   "): it is not applied outside its bins");
    }
    return static_cast<std::size_t>(found);
  }
  void InitBins(const CalibrationFile& cal, int k, const io::CsvReader& in,
                const ApplyOptions& options);
  void InitDrift(const CalibrationFile& cal, const FitResult& level, const io::CsvReader& in,
                 const ApplyOptions& options);

  std::vector<SensorModel> models_;
  std::vector<std::unique_ptr<Corrector>> correctors_;
  const CalibrationBins* bins_ = nullptr;
  bool by_column_ = false;
  int column_ = -1;
  io::TimeBase time_base_;
  int drift_column_ = -1;
  io::TimeBase drift_time_base_;
  Eigen::Vector3d drift_nT_per_day_ = Eigen::Vector3d::Zero();
  double drift_t0_s_ = 0.0;
};

/// Everything a row needs, resolved once from the calibration, the options and the header;
/// read-only while rows are corrected (threads share it).
struct ApplyPlan {
  std::array<int, 3> field{-1, -1, -1};  ///< header indices of the raw x, y, z
  double scale_to_nT = 1.0;              ///< nT per unit of the file's numbers
  io::FieldUnit unit = io::FieldUnit::kNanotesla;
  bool check_units = true;
  int num_channels = 0;
  std::vector<int> here;  ///< per channel: its header column, or -1 (from the telemetry)
  std::unique_ptr<io::TimeSeries> telemetry;  ///< null: every channel is in the data file
  int telemetry_time_column = -1;             ///< the data file's time column
  io::TimeBase telemetry_time_base;
  double max_gap_s = 0.0;
  const FitResult* level = nullptr;
  bool temperature = false;  ///< a temperature scale k is applied
  int temperature_index = -1;
  Eigen::Matrix3d a_matrix = Eigen::Matrix3d::Identity();  ///< model.Correction()
  bool aligned = false;  ///< the field is rotated into the attitude's body axes
  Eigen::Matrix3d body_from_sensor = Eigen::Matrix3d::Identity();
  std::unique_ptr<RowCorrection> correction;
  int decimals = 3;

  /// Every header column a row is read at (for io::CsvRowCursor's fast split).
  std::vector<int> Columns() const;
};

/// What the rows corrected so far gave, and the scratch space of one thread.
struct RowState {
  RowState() = default;
  explicit RowState(const ApplyPlan& plan)
      : u(plan.num_channels),
        uf(static_cast<Eigen::Index>(plan.telemetry ? plan.telemetry->names.size() : 0)) {}
  Eigen::VectorXd u, uf;
  std::size_t hint = 0;  ///< telemetry interpolation hint
  std::size_t rows_in = 0, rows_out = 0;
  std::size_t outside = 0, gap = 0;  ///< rows without telemetry: outside its span, in a gap
  /// Raw |B| (nT) of the first kCheckRows rows (with check_units), for the unit check.
  std::vector<double> first_mags;
};

/// Refuses a median of `mags` (nT) outside the plausible range of the plan's unit, then clears
/// `mags` (nothing to check if empty or check_units is off).
void CheckUnits(const ApplyPlan& plan, const std::string& source, std::vector<double>* mags);

/// Output text of a run of rows, reused from chunk to chunk. Why not std::string: its memory
/// is touched a 4 KiB page at a time, and on a virtual machine each first touch is a trap of
/// microseconds; this buffer's memory comes from io::csv_detail::AllocatePages (populated at
/// once, or huge pages from 2 MiB), and it is never zero-filled.
class OutputBuffer {
 public:
  OutputBuffer() = default;
  OutputBuffer(const OutputBuffer&) = delete;
  OutputBuffer& operator=(const OutputBuffer&) = delete;
  OutputBuffer(OutputBuffer&& o) noexcept { Swap(o); }
  OutputBuffer& operator=(OutputBuffer&& o) noexcept {
    Swap(o);
    return *this;
  }
  ~OutputBuffer() {
    if (data_) io::csv_detail::FreePages(data_, capacity_);
  }
  std::string_view view() const { return {data_, size_}; }
  std::size_t size() const { return size_; }
  void clear() { size_ = 0; }
  /// Room for `bytes` in all without moving.
  void reserve(std::size_t bytes) {
    if (bytes <= capacity_) return;
    char* d = static_cast<char*>(io::csv_detail::AllocatePages(bytes));
    if (size_ > 0) std::memcpy(d, data_, size_);
    if (data_) io::csv_detail::FreePages(data_, capacity_);
    data_ = d;
    capacity_ = bytes;
  }
  void append(const char* p, std::size_t n) {
    if (size_ + n > capacity_) reserve(std::max(2 * capacity_, size_ + n));
    std::memcpy(data_ + size_, p, n);
    size_ += n;
  }

 private:
  void Swap(OutputBuffer& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    std::swap(capacity_, o.capacity_);
  }
  char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t capacity_ = 0;
};

/// Appends a row of the output: the input row's text and the calibrated field x, y, z, |B|.
inline void AppendCalibratedRow(std::string_view row_text, const Eigen::Vector3d& b, int decimals,
                                OutputBuffer* out) {
  char tail[4 * (io::kFixedNumberMaxChars + 1) + 1];
  char* p = tail;
  for (int i = 0; i < 4; ++i) {
    *p++ = ',';
    p = io::WriteFixed(p, i < 3 ? b[i] : b.norm(), decimals);
  }
  *p++ = '\n';
  out->append(row_text.data(), row_text.size());
  out->append(tail, static_cast<std::size_t>(p - tail));
}

/// The first part of a row: counts it and reads its raw field (nT), kept for the unit check
/// among the first kCheckRows rows of `s`.
template <class Row>
Eigen::Vector3d ReadRaw(const ApplyPlan& p, const Row& row, RowState* s) {
  ++s->rows_in;
  const Eigen::Vector3d raw(row.Number(p.field[0]) * p.scale_to_nT,
                            row.Number(p.field[1]) * p.scale_to_nT,
                            row.Number(p.field[2]) * p.scale_to_nT);
  if (p.check_units && s->rows_in <= kCheckRows) s->first_mags.push_back(raw.norm());
  return raw;
}

/// The rest of a row: its channels (a row without telemetry is dropped and counted), the
/// correction, and the output line appended to `out`. Throws InputError at the row.
template <class Row>
void CorrectRow(const ApplyPlan& p, const Row& row, Eigen::Vector3d raw, RowState* s,
                OutputBuffer* out) {
  if (p.telemetry) {
    const io::TimeSeries& ts = *p.telemetry;
    const double t = ReadTime(p.telemetry_time_base, row, p.telemetry_time_column);
    if (!io::InterpolateAt(ts, t, p.max_gap_s, &s->hint, s->uf)) {
      ++(t < ts.time_s.front() || t > ts.time_s.back() ? s->outside : s->gap);
      return;
    }
  }
  for (int k = 0, f = 0; k < p.num_channels; ++k) {
    const int c = p.here[static_cast<std::size_t>(k)];
    s->u[k] = c >= 0 ? row.Number(c) : s->uf[f++];
  }
  raw -= p.correction->Drift(row);
  Eigen::Vector3d b;
  if (p.temperature) {
    b = CorrectWithTemperature(*p.level, p.a_matrix, raw, s->u, p.temperature_index);
  } else {
    p.correction->Correct(row, raw, s->u, &b);
  }
  if (p.aligned) b = p.body_from_sensor * b;
  if (!b.allFinite() || !std::isfinite(b.norm())) {
    row.Fail(-1,
             "the calibrated field overflows (not a finite number): the values of this row "
             "or the calibration's parameters are too extreme");
  }
  AppendCalibratedRow(row.row_text(), b, p.decimals, out);
  ++s->rows_out;
}

}  // namespace magcal::workflow::detail
