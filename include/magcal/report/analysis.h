#pragma once
// What a report shows, computed once from a calibration and the user's data sets: each fitted
// model level applied to each data set (residuals, RMSE), the current-induced bias, the
// direction coverage. Figures and the summary only format these numbers.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/report/coverage.h"

namespace magcal::report {

/// A calibration to report on and the data to show it against.
struct ReportInput {
  /// The fitted model levels of one calibration (any subset of bias, bias-scale, constant, full,
  /// each at most once), e.g. workflow::CalibrationFile::levels. At least one.
  std::vector<FitResult> levels;
  /// Index into `levels` of the chosen calibration.
  int selected = 0;
  /// The data sets, at least one. The figures of a single pass show the first; every set enters
  /// the cross-validation table. Each must hold the calibration's channels (by name, any order)
  /// and a reference magnitude (or the calibration must have estimated a constant one).
  std::vector<Dataset> datasets;
  /// Report title and where the calibration came from (shown in the summary).
  std::string title = "magcal calibration report";
  std::string calibration_source;
  /// The data file the calibration was fitted on, as Dataset::source names it (empty: unknown).
  /// A data set with this source is marked "fit" in the cross-validation table, others "held out".
  std::string fitted_source;
  /// A noise floor the user states (nT, 1σ of the magnitude residual), drawn on the histogram
  /// beside the fitted σ; 0 for none.
  double stated_noise_floor_nT = 0.0;
  /// Remarks printed with the calibration's facts (e.g. levels the caller fitted in addition).
  std::vector<std::string> notes;
  /// A binned calibration's bins (binned_fit.h: label, bounds, model, 1σ) and the 9 + 3K flags
  /// of the parameters estimated per bin (SensorModel::ParameterNames order); empty when the
  /// calibration has no bins. Only figure 9 uses them.
  std::vector<BinFit> bins;
  std::vector<bool> per_bin_parameters;
  bool bins_by_column = false;  ///< the bins are a column's values (else time bins)

  /// True if the input can be reported on; otherwise false with the reason in `why`.
  bool IsValid(std::string* why = nullptr) const;
};

/// Every level of the calibration applied to one data set.
struct DatasetEvaluation {
  std::string name;  ///< the data set's source, or "set N"
  bool is_fit_set = false;
  Eigen::Index num_samples = 0;
  /// Time of each sample from the set's first one (s); the sample index if the set has no time.
  Eigen::VectorXd elapsed_s;
  bool has_time = false;
  double start_s = 0.0;  ///< time of the first sample (s; Unix seconds if absolute), 0 without
  /// times
  /// Reference magnitude of each sample (nT); without one in the data, the mean calibrated |B| of
  /// the selected level (and each level's residuals are about its own mean).
  Eigen::VectorXd ref_nT;
  Eigen::VectorXd raw_magnitude_nT;  ///< |raw| (nT)
  double rmse_raw_nT = 0.0;          ///< RMS of |raw| − ref_nT over every sample (nT)
  /// Per level (the order of ReportInput::levels): |B_cal| − R of every sample (nT) and its RMS.
  std::vector<Eigen::VectorXd> residual_nT;
  std::vector<double> rmse_nT;
};

/// The numbers behind a report.
struct ReportAnalysis {
  std::vector<DatasetEvaluation> sets;  ///< one per ReportInput::datasets, same order
  /// Calibrated field of the first data set under the selected level, 3×N (nT, sensor frame).
  Eigen::Matrix3Xd calibrated_nT;
  /// Current-induced bias S·u(t) of the first data set under the selected level (or, if it has
  /// no S, the first level that has one), 3×N (nT, sensor frame); 0 rows when no level has S.
  Eigen::Matrix3Xd current_bias_nT;
  int current_bias_level = -1;  ///< index of the level current_bias_nT comes from, -1 if none
  /// Directions of calibrated_nT on the equal-area grid.
  SphereCoverage coverage;
  /// Index into ReportInput::levels of the constant-parameter level shown in figure 1 (the
  /// constant level, else the best lower level), -1 if none; and of the time-varying (full) one.
  int constant_level = -1;
  int full_level = -1;
};

/// Applies every level to every data set. Throws InputError if the input is not valid (see
/// ReportInput::IsValid), a data set fails Dataset::Validate, lacks a channel of the calibration
/// (naming the set and the channel).
ReportAnalysis Analyze(const ReportInput& input);

/// The channels of `data` reordered to `channel_names` (a K×N matrix). Throws InputError naming
/// the data set's source and the missing channel.
Eigen::MatrixXd ChannelsInOrder(const Dataset& data, const std::vector<std::string>& channel_names);

}  // namespace magcal::report
