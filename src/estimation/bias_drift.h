#pragma once
// The slow linear drift of the bias, b(t) = b₀ + ḃ·(t − t₀)/86400 (ḃ nT/day), fitted as the S
// column of one more channel, d(t) = (t − t₀)/86400 (days): the magnitude residual is linear in
// the bias and in S alike, so the drift takes the closed-form start, the refinement, the
// covariance and the diagnostics of S unchanged. Internal to magcal_estimation.
#include <string>

#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"

namespace magcal::estimation_detail {

/// Name of the drift channel inside the fit (it shows in diagnostics about its S column).
inline constexpr const char* kDriftChannelName = "bias_drift_days";

/// The data with the drift channel appended, and the translation of options and results.
class DriftProblem {
 public:
  /// Throws InputError if the data have no (finite) times or already have a channel of the drift
  /// channel's name, or if `options` ask for a time shift below the full level.
  DriftProblem(const DatasetView& data, const FitOptions& options);

  /// The data with the channel (t − t₀)/86400 last (K + 1 channels).
  const Dataset& augmented() const { return augmented_; }
  double reference_time_s() const { return t0_s_; }

  /// Options of the fit on augmented(): level full with the drift's S column free and the real
  /// channels' S held (below full), the scales and angles held as the level would leave them;
  /// a prior gains a zero S column; the drift itself off.
  FitOptions Transform(const FitOptions& options) const;

  /// The fit on augmented() as the fit `options` asked for: the drift channel's S column moved
  /// to bias_drift_nT_per_day (σ from its covariance), every K + 1 array cut back to K, the
  /// level restored.
  FitResult Strip(FitResult fit, const FitOptions& options) const;

 private:
  Dataset augmented_;
  double t0_s_ = 0.0;
};

}  // namespace magcal::estimation_detail
