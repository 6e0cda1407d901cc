#include "magcal/workflow/apply.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "column_resolution.h"
#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/io/columns.h"
#include "magcal/io/csv_writer.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/time_column.h"
#include "magcal/io/units.h"
#include "magcal/realtime/corrector.h"
#include "magcal/workflow/dataset_reader.h"
#include "magcal/workflow/level_terms.h"

namespace magcal::workflow {
namespace {
std::string ShortSeconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g s", s);
  return b;
}

/// The correction of each row: one model, or the bin's model of a binned calibration chosen by
/// the row's time or bin column. Rows outside every bin are refused (never extrapolated).
class RowCorrection {
 public:
  RowCorrection(const CalibrationFile& cal, const FitResult& level, const SensorModel& model,
                const io::CsvReader& in, const ApplyOptions& options) {
    models_.push_back(model);
    if (cal.bins) InitBins(cal, model.num_channels(), in, options);
    if (level.has_bias_drift) InitDrift(cal, level, in, options);
    // The same arithmetic as flight code: the allocation-free Corrector (and so the C API and
    // the exported C header), bit for bit, up to its compile-time maximum of channels
    // (MAGCAL_C_MAX_CHANNELS); more channels are corrected with SensorModel::Correct (the same
    // formula, not necessarily the same last bit).
    if (model.num_channels() <= Corrector::kMaxChannels) {
      for (const SensorModel& m : models_) correctors_.push_back(std::make_unique<Corrector>(m));
    }
  }
  /// The bias drift at the row's time, ḃ·(t − t₀)/86400 (nT; zero without a drift): raw minus
  /// it is corrected with the bias b₀ of t₀.
  Eigen::Vector3d Drift(const io::CsvReader& in) {
    if (drift_column_ < 0) return Eigen::Vector3d::Zero();
    const double t = drift_time_base_.Read(in, drift_column_);
    return drift_nT_per_day_ * ((t - drift_t0_s_) / 86400.0);
  }
  void Correct(const io::CsvReader& in, const Eigen::Vector3d& raw, const Eigen::VectorXd& u,
               Eigen::Vector3d* b) {
    std::size_t j = 0;
    if (bins_) {
      const double key = by_column_ ? in.Number(column_) : time_base_.Read(in, column_);
      const int found = bins_->Find(key);
      if (found < 0) {
        in.Fail(column_, (by_column_ ? "value " + std::to_string(key) : "time " + FormatIso8601Utc(key)) +
                             " is in no bin of the binned calibration (" + bins_->Describe() +
                             "): it is not applied outside its bins");
      }
      j = static_cast<std::size_t>(found);
    }
    if (!correctors_.empty()) {
      correctors_[j]->Correct(raw.data(), u.data(), b->data());
    } else {
      *b = models_[j].Correct(raw, u);
    }
  }

 private:
  void InitBins(const CalibrationFile& cal, int k, const io::CsvReader& in,
                const ApplyOptions& options) {
    bins_ = &*cal.bins;
    models_.clear();
    for (const BinFit& f : bins_->bins) {
      SensorModel m = f.model;
      if (k == 0) m.s_nT_per_unit.resize(3, 0);
      models_.push_back(m);
    }
    by_column_ = bins_->spec.kind == BinKind::kColumn;
    if (by_column_) {
      column_ = in.RequireColumn(bins_->spec.column, "bin column of the binned calibration");
      return;
    }
    const std::string requested =
        options.time_column.empty() ? cal.meta.time_column : options.time_column;
    column_ = io::FindTimeColumn(in.header(), requested, in.source());
    if (column_ < 0) {
      throw InputError("the calibration's parameters change with time (" + bins_->Describe() +
                           "): the data need a time column (--time-col)",
                       in.source());
    }
    const std::string units = options.time_units.empty() ? cal.meta.time_unit : options.time_units;
    time_base_ = io::ResolveTimeBase(in.header()[static_cast<std::size_t>(column_)], units,
                                     options.time_offset, in.source());
  }

  void InitDrift(const CalibrationFile& cal, const FitResult& level, const io::CsvReader& in,
                 const ApplyOptions& options) {
    const std::string requested =
        options.time_column.empty() ? cal.meta.time_column : options.time_column;
    drift_column_ = io::FindTimeColumn(in.header(), requested, in.source());
    if (drift_column_ < 0) {
      throw InputError("the calibration's bias drifts with time (--drift): the data need a time "
                       "column (--time-col)",
                       in.source());
    }
    const std::string units = options.time_units.empty() ? cal.meta.time_unit : options.time_units;
    drift_time_base_ = io::ResolveTimeBase(in.header()[static_cast<std::size_t>(drift_column_)],
                                           units, options.time_offset, in.source());
    drift_nT_per_day_ = level.bias_drift_nT_per_day;
    drift_t0_s_ = level.bias_drift_reference_time_s;
  }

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

/// The level `options.level` names (default: the selected one), refused if it is not a valid
/// sensor model.
const FitResult& ChooseLevel(const CalibrationFile& cal, const ApplyOptions& options) {
  const FitResult* level = &cal.Selected();
  if (!options.level.empty()) {
    level = nullptr;
    for (ModelLevel l : kModelLevels) {
      if (options.level == ToString(l)) level = cal.Find(l);
    }
    if (!level) {
      throw InputError("the calibration has no level '" + options.level + "'", "--level");
    }
  }
  std::string why;
  if (!level->model.IsValid(&why)) {
    throw InputError("the " + std::string(ToString(level->level)) +
                     " level is not a valid sensor model: " + why);
  }
  return *level;
}

/// The level's model as applied: without channels when S is zero everywhere (bias, bias-scale,
/// constant, and every bin of a binned calibration) and no temperature scale needs them. Only
/// the selected level of a binned calibration can be applied.
SensorModel ModelToApply(const CalibrationFile& cal, const FitResult& level, bool temperature) {
  // A level without time-varying terms (S = 0: bias, bias-scale, constant) needs no channels.
  SensorModel model = level.model;
  bool s_zero = !temperature && model.num_channels() > 0 && model.s_nT_per_unit.cwiseAbs().maxCoeff() == 0.0;
  if (cal.bins) {
    if (&level != &cal.Selected()) {
      throw InputError("the calibration's parameters change with time: only its binned level '" +
                           std::string(ToString(cal.Selected().level)) + "' can be applied",
                       "--level");
    }
    for (const BinFit& f : cal.bins->bins) {
      s_zero = s_zero && f.model.s_nT_per_unit.cwiseAbs().maxCoeff() == 0.0;
    }
  }
  if (s_zero) model.s_nT_per_unit.resize(3, 0);
  return model;
}

/// Appends a row of the output: the input row's text and the calibrated field x, y, z, |B|.
void AppendCalibratedRow(std::string_view row_text, const Eigen::Vector3d& b, int decimals,
                         std::string* buf) {
  buf->append(row_text);
  for (int i = 0; i < 3; ++i) {
    buf->push_back(',');
    io::AppendNumber(buf, b[i], decimals);
  }
  buf->push_back(',');
  io::AppendNumber(buf, b.norm(), decimals);
  buf->push_back('\n');
}

/// Refuses an input without rows or without a row that had telemetry; warns about rows dropped
/// for want of telemetry (`outside` its span, in a `gap` longer than `max_gap_s`).
void FinishSummary(std::size_t outside, std::size_t gap, double max_gap_s,
                   const std::string& source, ApplySummary* sum) {
  if (sum->rows_in == 0)
    throw InputError("no data rows: the input has a header but no samples", source);
  if (sum->rows_out == 0) {
    throw InputError("no row has telemetry: all " + std::to_string(sum->rows_in) +
                         " lie outside the telemetry's span or in its gaps (never extrapolated)",
                     source);
  }
  if (sum->rows_dropped > 0) {
    sum->warnings.push_back(
        "dropped " + std::to_string(sum->rows_dropped) + " of " + std::to_string(sum->rows_in) +
        " rows without telemetry: " + std::to_string(outside) + " outside its time span, " +
        std::to_string(gap) + " in gaps longer than " + ShortSeconds(max_gap_s) +
        " (never extrapolated)");
  }
}

/// The telemetry file's channels merged by time, row by row (streaming interpolation).
struct StreamedTelemetry {
  std::unique_ptr<io::TimeSeries> ts;  ///< null: every channel is in the data file
  int time_column = -1;                ///< the data file's time column
  double max_gap_s = 0.0;
  io::TimeBase time_base;
};

/// Opens the telemetry file for the channels `far` (none: nothing to open). The data file's time
/// column and unit and the telemetry's time column and max gap are those the calibration file
/// recorded, unless the options say otherwise.
StreamedTelemetry OpenTelemetry(const CalibrationFile& cal, const io::CsvReader& in,
                                const std::vector<std::string>& far, const DatasetOptions& read,
                                const ApplyOptions& options) {
  StreamedTelemetry t;
  if (far.empty()) return t;
  const bool reuse_time = options.time_column.empty() && !cal.meta.time_column.empty() &&
                          in.FindColumn(cal.meta.time_column) >= 0;
  const std::string time_column = reuse_time ? cal.meta.time_column : options.time_column;
  const std::string time_units =
      options.time_units.empty() && reuse_time ? cal.meta.time_unit : options.time_units;
  const io::TimeSeriesOptions to = detail::TelemetryReadOptions(
      read, options.telemetry_time_column.empty() ? cal.meta.telemetry_time_column
                                                  : options.telemetry_time_column);
  t.ts = std::make_unique<io::TimeSeries>(io::ReadTimeSeries(options.telemetry_file, far, to));
  t.time_column = io::FindTimeColumn(in.header(), time_column, in.source());
  if (t.time_column < 0) {
    throw InputError("no time column to merge the telemetry on", in.source());
  }
  t.time_base = io::ResolveTimeBase(in.header()[static_cast<std::size_t>(t.time_column)],
                                    time_units, options.time_offset, in.source());
  t.max_gap_s =
      io::EffectiveMaxGap(*t.ts, options.max_gap_s > 0 ? options.max_gap_s : cal.meta.max_gap_s);
  return t;
}

/// The output's header line: the input's columns and the calibrated field's, named for its
/// frame and unit (warnings for a relative scale or the alignment's body axes into `warnings`).
std::string OutputHeader(const io::CsvReader& in, const FitResult& level,
                         std::vector<std::string>* warnings) {
  std::string line = in.header_line_text();
  // With an unknown constant reference the overall scale is the raw x axis's, not nT.
  const bool relative = level.reference == ReferenceMode::kUnknownConstant;
  const bool aligned = level.alignment.estimated;
  if (relative) {
    warnings->push_back(
        "the calibration estimated an unknown constant |B| (--ref-unknown): the corrected field "
        "is in the raw x axis's units, not nT; the columns are named bx_cal_xunit, ...");
  }
  static constexpr const char* kNt[] = {"bx_cal_nT", "by_cal_nT", "bz_cal_nT", "b_cal_nT"};
  static constexpr const char* kRel[] = {"bx_cal_xunit", "by_cal_xunit", "bz_cal_xunit",
                                         "b_cal_xunit"};
  // With an alignment rotation the field is in the attitude's body axes.
  static constexpr const char* kBody[] = {"bx_cal_body_nT", "by_cal_body_nT", "bz_cal_body_nT",
                                          "b_cal_nT"};
  if (aligned) {
    warnings->push_back(
        "the calibration carries an alignment rotation (vector calibration against attitude in " +
        level.alignment.reference_frame +
        "): the calibrated field is in the attitude's body axes, columns bx_cal_body_nT, ...");
  }
  for (const char* n : aligned ? kBody : (relative ? kRel : kNt)) {
    line.push_back(',');
    line.append(n);
  }
  line.push_back('\n');
  return line;
}

}  // namespace

bool ApplyOptions::IsValid(std::string* why) const {
  if (decimals < 0 || decimals > 12) {
    if (why) *why = "decimals must be in 0..12";
    return false;
  }
  if (!(std::isfinite(max_gap_s) && max_gap_s >= 0)) {
    if (why) *why = "--max-gap must be >= 0";
    return false;
  }
  return true;
}

ApplySummary ApplyCalibration(const CalibrationFile& cal, io::CsvReader& in,
                              io::AtomicOutputFile& out, const ApplyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const FitResult* level = &ChooseLevel(cal, options);
  // τ cannot be applied row by row (refused); k and the alignment rotation are applied.
  RefuseUnsupportedTerms(*level, "apply", /*temperature_supported=*/true,
                         /*drift_supported=*/true);
  const bool temperature = HasTemperatureScale(*level);
  const bool aligned = level->alignment.estimated;
  const SensorModel model = ModelToApply(cal, *level, temperature);
  const int K = model.num_channels();
  const std::vector<std::string>& cal_channels =
      level->channel_names.empty() ? cal.meta.channel_names : level->channel_names;
  const int temperature_index = temperature ? TemperatureChannelIndex(*level, cal_channels) : -1;
  const Eigen::Matrix3d a_matrix = model.Correction();
  const Eigen::Matrix3d body_from_sensor = level->alignment.SensorFromBody().transpose();

  const auto& header = in.header();
  DatasetOptions read;  // the reading options ApplyOptions shares with LoadDataset
  read.field_columns = options.field_columns;
  read.units = options.units;
  read.counts_scale_nT = options.counts_scale_nT;
  read.time_units = options.time_units;
  read.time_offset = options.time_offset;
  const detail::FieldColumns field =
      detail::ResolveFieldColumns(header, read, in.source(), &cal.meta);
  const std::array<int, 3>& fc = field.index;
  const double scale = field.scale_to_nT;
  const io::FieldUnit unit = field.unit;
  // The unit check on the first rows' median |B| (in the file's unit).
  constexpr std::size_t kCheckRows = 1000;
  std::vector<double> first_mags;
  auto check_units = [&] {
    if (!options.check_units || first_mags.empty()) return;
    auto mid = first_mags.begin() + static_cast<std::ptrdiff_t>(first_mags.size() / 2);
    std::nth_element(first_mags.begin(), mid, first_mags.end());
    io::CheckFieldMagnitude(*mid / scale, unit, scale, in.source());
    first_mags.clear();
  };

  // Channels: from this file, else from the telemetry file.
  std::vector<std::string> names =
      options.aux_columns.empty() ? cal.meta.channel_names : options.aux_columns;
  if (K == 0) names.clear();
  if (static_cast<int>(names.size()) != K) {
    throw InputError("the calibration has " + std::to_string(K) + " channels but " +
                         std::to_string(names.size()) + " were named",
                     "--aux");
  }
  const detail::ChannelColumns channels = detail::ResolveChannelColumns(
      in, names, !options.telemetry_file.empty(), "telemetry channel of the calibration");
  const std::vector<int>& here = channels.here;
  const std::vector<std::string>& far = channels.far;
  StreamedTelemetry tel = OpenTelemetry(cal, in, far, read, options);
  const io::TimeSeries* ts = tel.ts.get();
  const double max_gap = tel.max_gap_s;

  RowCorrection correction(cal, *level, model, in, options);
  ApplySummary sum;
  out.Write(OutputHeader(in, *level, &sum.warnings));

  Eigen::VectorXd u(K), uf(static_cast<Eigen::Index>(far.size()));
  std::size_t hint = 0;
  std::size_t outside = 0, gap = 0;
  std::string buf;
  buf.reserve(1 << 16);
  while (in.Next()) {
    ++sum.rows_in;
    Eigen::Vector3d raw(in.Number(fc[0]) * scale, in.Number(fc[1]) * scale,
                        in.Number(fc[2]) * scale);
    if (sum.rows_in <= kCheckRows && options.check_units) {
      first_mags.push_back(raw.norm());
      if (sum.rows_in == kCheckRows) check_units();
    }
    if (ts) {
      const double t = tel.time_base.Read(in, tel.time_column);
      if (!io::InterpolateAt(*ts, t, max_gap, &hint, uf)) {
        ++sum.rows_dropped;
        if (t < ts->time_s.front() || t > ts->time_s.back())
          ++outside;
        else
          ++gap;
        continue;
      }
    }
    for (int k = 0, f = 0; k < K; ++k) {
      const int c = here[static_cast<std::size_t>(k)];
      u[k] = c >= 0 ? in.Number(c) : uf[f++];
    }
    raw -= correction.Drift(in);
    Eigen::Vector3d b;
    if (temperature) {
      b = CorrectWithTemperature(*level, a_matrix, raw, u, temperature_index);
    } else {
      correction.Correct(in, raw, u, &b);
    }
    if (aligned) b = body_from_sensor * b;
    if (!b.allFinite() || !std::isfinite(b.norm())) {
      in.Fail(-1, "the calibrated field overflows (not a finite number): the values of this row "
                  "or the calibration's parameters are too extreme");
    }
    AppendCalibratedRow(in.row_text(), b, options.decimals, &buf);
    ++sum.rows_out;
    if (buf.size() > (1 << 16) - 512) {
      out.Write(buf);
      buf.clear();
    }
  }
  check_units();  // fewer than kCheckRows rows
  out.Write(buf);
  FinishSummary(outside, gap, max_gap, in.source(), &sum);
  return sum;
}

}  // namespace magcal::workflow
