#pragma once
// Cross-validation: the parameters fitted on one data set applied to others (set 1's
// calibration applied to sets 2 and 3, as Springmann & Cutler validate theirs), the magnitude RMSE
// before and after for every model level of the calibration file.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

struct CrossValidationRow {
  std::string set;  ///< the data set's source
  Eigen::Index num_samples = 0;
  double rmse_before_nT = 0.0;        ///< RMS of |raw| − R
  std::vector<double> rmse_after_nT;  ///< RMS of |A(raw − c)| − R, one per level of the file
};

struct CrossValidationTable {
  std::vector<std::string> level_names;  ///< the file's levels, in its order
  int selected = 0;                      ///< index of the selected level
  std::vector<CrossValidationRow> rows;
  /// Fixed-width text table for a person.
  std::string Format() const;
  /// CSV: set,num_samples,rmse_before_nT,rmse_after_<level>_nT...
  std::string FormatCsv() const;
};

/// RMS of the magnitude residual |model.Correct(raw_i, u_i)| − R_i (nT). R_i is data.ref_nT; a
/// data set without a reference uses the mean corrected magnitude (the RMS is then the spread of
/// |B| about its mean, which is what an unknown-constant calibration can be judged by).
double MagnitudeRmse(const SensorModel& model, const Dataset& data);

/// Options of CrossValidate for binned calibrations. Plain struct with documented defaults.
struct CrossValidationOptions {
  /// Column bins: each set's values of the bin column (one vector per set); empty for time bins.
  std::vector<Eigen::VectorXd> bin_values;
  /// Add a column "shared-refit": the binned calibration's shared parameters held, its
  /// per-bin groups refitted on each whole set (a staged fit, FitOptions::prior and hold), so a
  /// set from another period validates the shared part (default false).
  bool refit_per_bin = false;
};

/// Applies every level of `calibration` to each data set. The data sets' channels must be the
/// calibration's (same names, same order); throws InputError otherwise. A binned calibration
/// (CalibrationFile::bins) applies each sample's bin, chosen by its time or by the set's values
/// of the bin column; a sample outside every bin is refused (InputError naming the set and the
/// bins) unless only the shared part is evaluated (refit_per_bin: then the binned level's column
/// is NaN for such a set).
CrossValidationTable CrossValidate(const CalibrationFile& calibration,
                                   const std::vector<Dataset>& sets,
                                   const CrossValidationOptions& options = {});

/// The shared part of a binned calibration on `data`: its per-bin groups refitted on the whole
/// set with every shared parameter held at the calibration's value; the RMSE (nT) of that fit
/// over every sample, NaN if the fit is not usable. Throws InputError without bins.
double SharedPartRmse(const CalibrationFile& calibration, const Dataset& data);

}  // namespace magcal::workflow
