#include "magcal/workflow/apply/apply.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <thread>

#include "apply/apply_chunks.h"
#include "apply/apply_row.h"
#include "dataset/column_resolution.h"
#include "magcal/core/error.h"
#include "magcal/io/columns.h"
#include "magcal/io/telemetry.h"
#include "magcal/io/time_column.h"
#include "magcal/workflow/apply/level_terms.h"
#include "magcal/workflow/dataset/dataset_reader.h"

namespace magcal::workflow {
namespace {
std::string ShortSeconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g s", s);
  return b;
}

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
  bool s_zero =
      !temperature && model.num_channels() > 0 && model.s_nT_per_unit.cwiseAbs().maxCoeff() == 0.0;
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

/// Opens the telemetry file for the channels `far` (none: nothing to open) into `plan`. The data
/// file's time column and unit and the telemetry's time column and max gap are those the
/// calibration file recorded, unless the options say otherwise.
void OpenTelemetry(const CalibrationFile& cal, const io::CsvReader& in,
                   const std::vector<std::string>& far, const DatasetOptions& read,
                   const ApplyOptions& options, detail::ApplyPlan* plan) {
  if (far.empty()) return;
  const bool reuse_time = options.time_column.empty() && !cal.meta.time_column.empty() &&
                          in.FindColumn(cal.meta.time_column) >= 0;
  const std::string time_column = reuse_time ? cal.meta.time_column : options.time_column;
  const std::string time_units =
      options.time_units.empty() && reuse_time ? cal.meta.time_unit : options.time_units;
  const io::TimeSeriesOptions to = detail::TelemetryReadOptions(
      read, options.telemetry_time_column.empty() ? cal.meta.telemetry_time_column
                                                  : options.telemetry_time_column);
  plan->telemetry =
      std::make_unique<io::TimeSeries>(io::ReadTimeSeries(options.telemetry_file, far, to));
  plan->telemetry_time_column = io::FindTimeColumn(in.header(), time_column, in.source());
  if (plan->telemetry_time_column < 0) {
    throw InputError("no time column to merge the telemetry on", in.source());
  }
  plan->telemetry_time_base =
      io::ResolveTimeBase(in.header()[static_cast<std::size_t>(plan->telemetry_time_column)],
                          time_units, options.time_offset, in.source());
  plan->max_gap_s = io::EffectiveMaxGap(
      *plan->telemetry, options.max_gap_s > 0 ? options.max_gap_s : cal.meta.max_gap_s);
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

/// Everything the rows need, from the calibration, the options and `in`'s header.
detail::ApplyPlan MakePlan(const CalibrationFile& cal, const io::CsvReader& in,
                           const ApplyOptions& options) {
  detail::ApplyPlan plan;
  plan.level = &ChooseLevel(cal, options);
  const FitResult& level = *plan.level;
  // τ cannot be applied row by row (refused); k and the alignment rotation are applied.
  RefuseUnsupportedTerms(level, "apply", /*temperature_supported=*/true,
                         /*drift_supported=*/true);
  plan.temperature = HasTemperatureScale(level);
  plan.aligned = level.alignment.estimated;
  const SensorModel model = ModelToApply(cal, level, plan.temperature);
  plan.num_channels = model.num_channels();
  const std::vector<std::string>& cal_channels =
      level.channel_names.empty() ? cal.meta.channel_names : level.channel_names;
  plan.temperature_index = plan.temperature ? TemperatureChannelIndex(level, cal_channels) : -1;
  plan.a_matrix = model.Correction();
  plan.body_from_sensor = level.alignment.SensorFromBody().transpose();
  plan.decimals = options.decimals;
  plan.check_units = options.check_units;

  DatasetOptions read;  // the reading options ApplyOptions shares with LoadDataset
  read.field_columns = options.field_columns;
  read.units = options.units;
  read.counts_scale_nT = options.counts_scale_nT;
  read.time_units = options.time_units;
  read.time_offset = options.time_offset;
  const detail::FieldColumns field =
      detail::ResolveFieldColumns(in.header(), read, in.source(), &cal.meta);
  plan.field = field.index;
  plan.scale_to_nT = field.scale_to_nT;
  plan.unit = field.unit;

  // Channels: from this file, else from the telemetry file.
  std::vector<std::string> names =
      options.aux_columns.empty() ? cal.meta.channel_names : options.aux_columns;
  if (plan.num_channels == 0) names.clear();
  if (static_cast<int>(names.size()) != plan.num_channels) {
    throw InputError("the calibration has " + std::to_string(plan.num_channels) + " channels but " +
                         std::to_string(names.size()) + " were named",
                     "--aux");
  }
  const detail::ChannelColumns channels = detail::ResolveChannelColumns(
      in, names, !options.telemetry_file.empty(), "telemetry channel of the calibration");
  plan.here = channels.here;
  OpenTelemetry(cal, in, channels.far, read, options, &plan);
  plan.correction = std::make_unique<detail::RowCorrection>(cal, level, model, in, options);
  return plan;
}

/// The row-by-row path: every remaining row of `in` read, corrected and written on this thread.
detail::RowState ApplyRowByRow(const detail::ApplyPlan& plan, io::CsvReader& in,
                               io::AtomicOutputFile& out, const ProgressCallback& progress) {
  detail::RowState s(plan);
  Progress report;
  report.phase = "applying to " + in.source();
  report.total = in.input_size();
  detail::OutputBuffer buf;
  buf.reserve(1 << 16);
  while (in.Next()) {
    const Eigen::Vector3d raw = detail::ReadRaw(plan, in, &s);
    if (s.rows_in == detail::kCheckRows) detail::CheckUnits(plan, in.source(), &s.first_mags);
    detail::CorrectRow(plan, in, raw, &s, &buf);
    if (buf.size() > (1 << 16) - 512) {
      out.Write(buf.view());
      buf.clear();
      report.done = in.bytes_read();
      if (progress) progress(report);
    }
  }
  out.Write(buf.view());
  report.done = in.bytes_read();
  report.finished = true;
  if (progress) progress(report);
  return s;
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
  if (threads < 0) {
    if (why) *why = "--threads must be >= 0 (0: every hardware thread)";
    return false;
  }
  if (chunk_bytes < 1) {
    if (why) *why = "chunk_bytes must be >= 1";
    return false;
  }
  return true;
}

ApplySummary ApplyCalibration(const CalibrationFile& cal, io::CsvReader& in,
                              io::AtomicOutputFile& out, const ApplyOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  const detail::ApplyPlan plan = MakePlan(cal, in, options);
  ApplySummary sum;
  out.Write(OutputHeader(in, *plan.level, &sum.warnings));
  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  detail::RowState s;
  if (threads == 1) {
    s = ApplyRowByRow(plan, in, out, options.progress);
  } else {
    s = detail::ApplyInChunks(plan, in, out, {threads, options.chunk_bytes, options.progress});
  }
  detail::CheckUnits(plan, in.source(), &s.first_mags);  // fewer than kCheckRows rows
  sum.rows_in = s.rows_in;
  sum.rows_out = s.rows_out;
  sum.rows_dropped = s.outside + s.gap;
  FinishSummary(s.outside, s.gap, plan.max_gap_s, in.source(), &sum);
  return sum;
}

}  // namespace magcal::workflow
