#pragma once
// A data set streamed through the recursive estimator, one sample at a time, emitting the
// estimate and its 1σ at a chosen rate (`magcal track`). Without a prior, a batch fit over the
// first samples (the closed-form start and refinement of calibrate.h) provides it: an EKF started
// from the identity with a diffuse prior linearises far from the truth and its covariance
// becomes over-confident (docs/realtime.md gives the numbers).

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/realtime/recursive_estimator.h"

namespace magcal {

/// Options of TrackDataset. Plain struct with documented defaults.
struct TrackOptions {
  RecursiveEstimatorOptions filter;
  /// Emit an estimate whenever this much data time (s) has passed since the last one (and at
  /// the last sample); 0 emits every sample. Without times, samples are 1 s apart.
  double output_interval_s = 60.0;
  /// Without a prior: the first this many samples are fitted in batch to start the filter.
  Eigen::Index warmup_samples = 600;
  /// Without a prior, if > 0: the warm-up is the samples within this many seconds of data time
  /// from the first sample instead (warmup_samples is then ignored); needs time stamps.
  double warmup_s = 0.0;
  /// Variance multiplier (≥ 1) applied to a given prior's covariance.
  double prior_inflation = 1.0;

  bool IsValid(std::string* why = nullptr) const;
};

/// One emitted estimate.
struct TrackRow {
  Eigen::Index sample = 0;  ///< 0-based index of the last sample included
  double time_s = 0.0;      ///< its time (s), or the index when the data has no times
  Eigen::VectorXd state;    ///< packed parameters (SensorModel::Pack order)
  Eigen::VectorXd sigma;    ///< their 1σ
  UpdateResult last_update;
};

enum class TrackStatus {
  kOk,      ///< every sample was processed
  kFailed,  ///< the warm-up fit failed (see message); nothing was tracked
};

struct TrackSummary {
  TrackStatus status = TrackStatus::kFailed;
  std::string message;
  /// "prior" (given), or "warm-up fit of the first N samples".
  std::string start;
  Eigen::Index warmup_samples_used = 0;
  RecursiveSummary filter;
  SensorModel final_model;
  Eigen::VectorXd final_sigma;
  Eigen::MatrixXd final_covariance;
};

/// Streams `data` (which must have a reference magnitude per sample) through the filter.
/// `prior` may be null (warm-up fit). `emit` receives each row. Throws InputError for invalid
/// options, a data set that fails Validate(), no reference, or a prior with another number of
/// channels than the data.
TrackSummary TrackDataset(const Dataset& data, const RecursivePrior* prior,
                          const TrackOptions& options,
                          const std::function<void(const TrackRow&)>& emit);

/// CSV header for rows: sample,time_s,<parameter names>,sigma_<parameter names>,
/// innovation_nT,innovation_sigma_nT,status.
std::string TrackCsvHeader(const std::vector<std::string>& channel_names);
/// One CSV line for a row (shortest round-trip numbers), newline-terminated.
std::string TrackCsvRow(const TrackRow& row);

}  // namespace magcal
