#include "apply/apply_row.h"

#include <algorithm>

#include "magcal/io/columns.h"

namespace magcal::workflow::detail {

RowCorrection::RowCorrection(const CalibrationFile& cal, const FitResult& level,
                             const SensorModel& model, const io::CsvReader& in,
                             const ApplyOptions& options) {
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

void RowCorrection::AddColumns(std::vector<int>* columns) const {
  if (bins_) columns->push_back(column_);
  if (drift_column_ >= 0) columns->push_back(drift_column_);
}

void RowCorrection::InitBins(const CalibrationFile& cal, int k, const io::CsvReader& in,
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

void RowCorrection::InitDrift(const CalibrationFile& cal, const FitResult& level,
                              const io::CsvReader& in, const ApplyOptions& options) {
  const std::string requested =
      options.time_column.empty() ? cal.meta.time_column : options.time_column;
  drift_column_ = io::FindTimeColumn(in.header(), requested, in.source());
  if (drift_column_ < 0) {
    throw InputError(
        "the calibration's bias drifts with time (--drift): the data need a time "
        "column (--time-col)",
        in.source());
  }
  const std::string units = options.time_units.empty() ? cal.meta.time_unit : options.time_units;
  drift_time_base_ = io::ResolveTimeBase(in.header()[static_cast<std::size_t>(drift_column_)],
                                         units, options.time_offset, in.source());
  drift_nT_per_day_ = level.bias_drift_nT_per_day;
  drift_t0_s_ = level.bias_drift_reference_time_s;
}

std::vector<int> ApplyPlan::Columns() const {
  std::vector<int> c(field.begin(), field.end());
  for (int h : here) {
    if (h >= 0) c.push_back(h);
  }
  if (telemetry) c.push_back(telemetry_time_column);
  if (correction) correction->AddColumns(&c);
  return c;
}

void CheckUnits(const ApplyPlan& plan, const std::string& source, std::vector<double>* mags) {
  if (!plan.check_units || mags->empty()) return;
  auto mid = mags->begin() + static_cast<std::ptrdiff_t>(mags->size() / 2);
  std::nth_element(mags->begin(), mid, mags->end());
  io::CheckFieldMagnitude(*mid / plan.scale_to_nT, plan.unit, plan.scale_to_nT, source);
  mags->clear();
}

}  // namespace magcal::workflow::detail
