#include "magcal/realtime/track.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {
namespace {

void AppendShortest(std::string* out, double v) {
  char buf[40];
  if (!std::isfinite(v)) {
    out->append("nan");
    return;
  }
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  out->append(buf);
}

/// Samples of the warm-up fit: those within options.warmup_s of the first sample's time, else
/// the first options.warmup_samples.
Eigen::Index WarmupLength(const Dataset& data, const TrackOptions& options) {
  if (!(options.warmup_s > 0)) return std::min(options.warmup_samples, data.size());
  if (data.time_s.size() != data.size() || data.size() == 0) {
    throw InputError("a warm-up in seconds needs time stamps (a time column); give it in samples",
                     data.source);
  }
  const double end_s = data.time_s[0] + options.warmup_s;
  Eigen::Index n = 0;
  while (n < data.size() && data.time_s[n] < end_s) ++n;
  return n;
}

std::string WarmupText(Eigen::Index n, const TrackOptions& options) {
  std::string s = "the first " + std::to_string(n) + " samples";
  if (options.warmup_s > 0) s += " (" + FormatSignificant(options.warmup_s) + " s)";
  return s;
}

}  // namespace

bool TrackOptions::IsValid(std::string* why) const {
  if (!filter.IsValid(why)) return false;
  auto fail = [why](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  if (!(output_interval_s >= 0) || !std::isfinite(output_interval_s)) {
    return fail("output interval must be finite and >= 0");
  }
  if (warmup_samples < 0) return fail("warm-up samples must be >= 0");
  if (!(warmup_s >= 0) || !std::isfinite(warmup_s)) {
    return fail("warm-up time must be finite and >= 0 s");
  }
  if (!(prior_inflation >= 1) || !std::isfinite(prior_inflation)) {
    return fail("prior inflation must be a finite number >= 1");
  }
  return true;
}

TrackSummary TrackDataset(const Dataset& data, const RecursivePrior* prior,
                          const TrackOptions& options,
                          const std::function<void(const TrackRow&)>& emit) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("track options: " + why);
  data.Validate();
  if (!data.has_reference()) {
    throw InputError("tracking needs a reference magnitude for every sample", data.source);
  }
  const int k = data.num_channels();
  TrackSummary summary;
  RecursivePrior start;
  Eigen::Index first = 0;
  if (prior) {
    if (prior->model.num_channels() != k) {
      throw InputError("the prior calibration has " + std::to_string(prior->model.num_channels()) +
                           " telemetry channels but the data has " + std::to_string(k),
                       data.source);
    }
    start =
        RecursivePrior::FromCalibration(prior->model, prior->covariance, options.prior_inflation);
    summary.start = "prior";
  } else {
    const Eigen::Index n = WarmupLength(data, options);
    FitOptions fit;
    fit.level = DefaultLevel(k);
    const FitResult r = Calibrate(data.Slice(0, n), fit);
    if (!r.summary.IsUsable() || r.HasErrors()) {
      summary.status = TrackStatus::kFailed;
      summary.message = "the warm-up fit of " + WarmupText(n, options) + " was " +
                        std::string(ToString(r.summary.status)) +
                        (r.HasErrors() ? " with errors" : "") + ": " + r.summary.message +
                        "; give a prior calibration (--prior) or more warm-up samples";
      for (const auto& d : r.diagnostics) {
        if (d.severity == DiagnosticSeverity::kError) summary.message += "; " + d.message;
      }
      return summary;
    }
    start = RecursivePrior::FromCalibration(r.model, r.covariance, options.prior_inflation);
    first = n;
    summary.warmup_samples_used = n;
    summary.start = "warm-up fit of " + WarmupText(n, options);
  }

  RecursiveEstimator ekf(start, options.filter);
  const bool has_time = data.time_s.size() == data.size();
  auto time_of = [&](Eigen::Index i) { return has_time ? data.time_s[i] : static_cast<double>(i); };
  TrackRow row;
  auto emit_row = [&](Eigen::Index i, const UpdateResult& last) {
    row.sample = i;
    row.time_s = time_of(i);
    row.state = ekf.state();
    row.sigma = ekf.sigma();
    row.last_update = last;
    if (emit) emit(row);
  };
  double last_emit_time = -INFINITY;
  if (first > 0) {
    emit_row(first - 1, UpdateResult{});
    last_emit_time = time_of(first - 1);
  }
  for (Eigen::Index i = first; i < data.size(); ++i) {
    const double dt = i > 0 ? time_of(i) - time_of(i - 1) : -1.0;
    const UpdateResult r = ekf.Update(
        data.raw_nT.data() + 3 * i, k > 0 ? data.aux.data() + k * i : nullptr, data.ref_nT[i], dt);
    const double t = time_of(i);
    if (i + 1 == data.size() || t - last_emit_time >= options.output_interval_s) {
      emit_row(i, r);
      last_emit_time = t;
    }
  }
  summary.status = TrackStatus::kOk;
  summary.message = "processed " + std::to_string(ekf.summary().num_samples) + " samples, " +
                    std::to_string(ekf.summary().num_accepted) + " accepted";
  summary.filter = ekf.summary();
  summary.final_model = ekf.model();
  summary.final_sigma = ekf.sigma();
  summary.final_covariance = ekf.covariance();
  return summary;
}

std::string TrackCsvHeader(const std::vector<std::string>& channel_names) {
  const std::vector<std::string> names = SensorModel::ParameterNames(channel_names);
  std::string out = "sample,time_s";
  for (const auto& n : names) out += "," + n;
  for (const auto& n : names) out += ",sigma_" + n;
  out += ",innovation_nT,innovation_sigma_nT,status\n";
  return out;
}

std::string TrackCsvRow(const TrackRow& row) {
  std::string out = std::to_string(row.sample);
  out += ',';
  AppendShortest(&out, row.time_s);
  for (Eigen::Index i = 0; i < row.state.size(); ++i) {
    out += ',';
    AppendShortest(&out, row.state[i]);
  }
  for (Eigen::Index i = 0; i < row.sigma.size(); ++i) {
    out += ',';
    AppendShortest(&out, row.sigma[i]);
  }
  out += ',';
  AppendShortest(&out, row.last_update.innovation_nT);
  out += ',';
  AppendShortest(&out, row.last_update.innovation_sigma_nT);
  out += ',';
  out += ToString(row.last_update.status);
  out += '\n';
  return out;
}

}  // namespace magcal
