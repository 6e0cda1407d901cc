#pragma once
// Cross-validation: the parameters fitted on one data set applied to others (set 1's
// calibration applied to sets 2 and 3, as Springmann & Cutler validate theirs), the magnitude RMSE before and after for
// every model level of the calibration file.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/workflow/calibration_json.h"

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

/// Applies every level of `calibration` to each data set. The data sets' channels must be the
/// calibration's (same names, same order); throws InputError otherwise. A binned calibration
/// (CalibrationFile::bins) applies each sample's bin, chosen by its time or by the set's values
/// of the bin column (`bin_values`, one vector per set, for column bins); a sample outside every
/// bin is refused (InputError naming the set and the bins).
CrossValidationTable CrossValidate(const CalibrationFile& calibration,
                                   const std::vector<Dataset>& sets,
                                   const std::vector<Eigen::VectorXd>& bin_values = {});

}  // namespace magcal::workflow
