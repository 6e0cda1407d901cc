#pragma once
// What a user asks of `calibrate`, whichever front end they use (the CLI's flags, the Python
// module's keywords, magcal.dask): how to read the data set, the model level, the fit options,
// the model terms, a staged fit (prior and held parameters), bins, the attitude-aided vector fit.
// The request checks its own combinations (Validate) with messages naming the option, so every
// front end refuses the same requests in the same words.

#include <optional>
#include <string>
#include <vector>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// A request that contradicts itself or holds a bad value. `option()` names the option as the
/// request names it (level, bins, bin_column, per_bin, fix, prior, vector, attitude_columns,
/// drift, drift_t0, loss, threads, time_shift, temperature_scale, ...): the Python keyword, and
/// the CLI flag with "--" and '-' for '_' (OptionFlag). An InputError (bad user input).
/// The reason names other options between backquotes (`bin_column`); message() and what() give
/// them plain (Python's keywords), CliMessage() as flags (--bin-column).
class RequestError : public InputError {
 public:
  RequestError(std::string option, const std::string& reason);
  const std::string& option() const { return option_; }
  /// The reason with every option named as a CLI flag.
  std::string CliMessage() const;

 private:
  std::string option_;
  std::string reason_;  ///< with the backquoted names
};

/// "--bin-column" for "bin_column": the CLI spelling of a request option.
std::string OptionFlag(const std::string& option);
/// `text` with each backquoted option name as a flag (`cli`) or plain.
std::string RenderOptionNames(const std::string& text, bool cli);

/// The reference switch of every front end: at most one of a reference column, a constant (nT,
/// non-zero), an unknown constant, or a field model (with an optional TLE file and satellite);
/// sets options->reference and its detail. Throws RequestError ("ref") for more than one, for a
/// TLE or satellite without a model, and for none when `required`.
void ChooseReference(const std::string& column, double constant_nT, bool unknown,
                     const std::string& model, bool required, DatasetOptions* options);

/// The level names a request takes: ToString of each ModelLevel, and "all".
inline constexpr const char* kAllLevels = "all";

/// Everything `calibrate` needs besides the samples. Plain struct with documented defaults.
struct CalibrateRequest {
  /// The data file ("-" = stdin; a CSV, PX4 ULog or ArduPilot DataFlash log), read with `data`.
  /// Empty when the samples are given to RunCalibrate in memory.
  std::string input;
  /// How to read the data set and where the reference magnitude comes from.
  DatasetOptions data;
  /// "bias", "bias-scale", "constant", "full", or "all" (every level up to the default's, compared
  /// by BIC with a hold-out RMSE; the best usable one is selected). "" = DefaultLevel
  /// (calibrate.h).
  std::string level;
  /// Loss, loss scale, iterations, tolerances, threads and the model terms (time shift,
  /// temperature scale, bias drift). The job sets `level`, `reference`, `prior`, `hold` and
  /// `fixed` from the request; what is given there is ignored.
  FitOptions fit;

  /// Staged fit: a prior calibration file (e.g. a ground calibration; "" = none) or one given in
  /// memory (takes precedence), whose values the parameters held by `fix` take; its channels are
  /// matched to the data's by name and unit.
  std::string prior;
  std::optional<CalibrationFile> prior_calibration;
  /// Held parameters: groups scale, angles, shape, bias, channels, or NAME[=VALUE]; comma lists.
  std::vector<std::string> fix;

  /// Parameters that change with time: "day", "week", "month" or a number of days ("" = none);
  /// or bins by the values of the channel `bin_column` (read like an aux channel, then taken out
  /// of the channels). `per_bin`: the groups fitted per bin.
  std::string bins;
  std::string bin_column;
  std::string per_bin = "bias";
  /// A bin needs at least this many samples per parameter fitted per bin (BinnedFitOptions).
  double bin_min_samples_per_parameter = 5.0;
  /// Bin values given in memory, one per sample (instead of bin_column; Python's bins=array).
  std::optional<Eigen::VectorXd> bin_values;

  /// Attitude-aided vector fit (needs data.attitude_columns and a model reference), with the
  /// thresholds of its attitude checks (VectorFitOptions).
  bool vector = false;
  double vector_mismatch_ratio = 10.0;
  double vector_noise_ratio = 3.0;

  /// Remove the noise bias of the magnitude fit (FitOptions::noise_variance_nT2): after a first
  /// fit, σ² is taken from its residual (RMSE², the noise along the field), and when the bias
  /// it implies in the scale factors, σ²/R², exceeds kNoiseBiasSignificance of their 1σ, the
  /// fit is made again with R read as R + σ²/R. A given reference only (an unknown constant
  /// absorbs it). Default on.
  bool correct_noise_bias = true;
  static constexpr double kNoiseBiasSignificance = 0.1;

  bool every_level() const { return level == kAllLevels; }
  bool binned() const { return !bins.empty() || !bin_column.empty() || bin_values.has_value(); }
  bool staged() const { return !prior.empty() || prior_calibration.has_value() || !fix.empty(); }

  /// Checks the options that do not need the data: the level's name, the loss, threads, the
  /// relations between options (bins need one level, the vector fit the plain model with a model
  /// reference, the drift excludes bins, ...) and each option's own IsValid. Throws RequestError.
  void Validate() const;
  /// The level fitted (for "all": the highest compared) for data with `num_channels` channels.
  /// Throws RequestError for "full" without channels.
  ModelLevel FitLevel(int num_channels) const;
};

}  // namespace magcal::workflow
