#pragma once
// A binned calibration (binned_fit.h) in the calibration file: the bins' bounds, their models and
// 1σ, and the choice of a sample's model. A binned calibration is never applied outside its bins:
// a time (or a column value) in no bin is refused, naming it.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/bins.h"

namespace magcal::workflow {

struct LoadedDataset;

/// The per-bin part of a calibration file (CalibrationFile::bins).
struct CalibrationBins {
  BinSpec spec;                          ///< what the bins are (time bins or a column)
  ParameterGroups per_bin;               ///< the groups estimated per bin
  std::vector<bool> per_bin_parameters;  ///< 9 + 3K flags (SensorModel::ParameterNames order)
  /// The bins: info (label, [begin_s, end_s), column value, samples), model, σ (9 + 3K; the
  /// covariance is not stored in the file), |B| of an unknown constant reference, RMSE.
  std::vector<BinFit> bins;

  /// From a fit's result.
  static CalibrationBins FromFit(const BinnedFitResult& fit);
  /// The bin of a time (s, the data's time base) or of a column value (column bins), else −1.
  int Find(double time_or_value) const;
  /// "the bins cover 2010-12-01 .. 2010-12-31 (30 day bins)" for messages.
  std::string Describe() const;
  /// Throws InputError unless every bin's model is valid and has `num_channels` channels, the
  /// bounds are finite and ordered and the bins do not overlap.
  void Check(int num_channels, const std::string& source) const;
};

/// The truth of a simulated bias drift as daily bins: each UTC day's model is `truth` with the
/// bias at the mean time of the day's samples, b(t) = bias + drift·(t − start_s)/86400.
CalibrationBins DriftTruthBins(const SensorModel& truth, const Eigen::Vector3d& drift_nT_per_day,
                               double start_s, const Eigen::VectorXd& time_s);

/// A table a person reads: one row per bin with its label, samples, RMSE and each per-bin
/// parameter as value ± 1σ.
std::string FormatBinsTable(const CalibrationBins& bins,
                            const std::vector<std::string>& channel_names);

/// The bins of a loaded data set under `spec`: time bins from its times (refused without a time
/// column), column bins from `column_values` (one per sample).
BinAssignment AssignDatasetBins(const Dataset& data, const BinSpec& spec,
                                const Eigen::VectorXd& column_values);

/// Removes channel `name` from a loaded data set (data and metadata) and returns its values; the
/// bin column is read as a channel and taken out before the fit. Throws InputError if absent.
Eigen::VectorXd TakeChannel(LoadedDataset* loaded, const std::string& name);

/// Each sample's bin under `bins` (−1 outside every bin): by time, or by `column_values`.
std::vector<int> SampleBins(const CalibrationBins& bins, const Dataset& data,
                            const Eigen::VectorXd& column_values);

}  // namespace magcal::workflow
