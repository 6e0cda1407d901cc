#pragma once
// The calibrate job: a request (calibrate_request.h) and the samples in, an outcome out: the
// calibration file with every level fitted, every diagnostic (plausibility included), the
// summary a person reads, the warnings and notes of the read, and whether the calibration is
// usable or refused, with the reason. The CLI (`magcal calibrate`), the Python module
// (magcal.calibrate) and magcal.dask run this job and only translate its inputs and outputs.
//
// The walk of one request: Validate → read the data set (LoadDataset: columns, units,
// reference) → the fit's level and reference mode → a staged fit's prior and held parameters
// → the fit (plain, every level, vector, binned; the model terms ride on the fit options) →
// plausibility → the calibration file → summary and the usable decision.

#include <optional>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/partial_sums.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/workflow/calibrate/calibrate_request.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/file/calibration_file.h"

namespace magcal::workflow {

/// What the job returns.
struct CalibrateOutcome {
  /// Every fitted level (one, or the ladder of "all"), the selected one, the metadata (how the
  /// data were read, a staged fit's prior), the bins of a binned fit.
  CalibrationFile file;
  /// The summary `magcal calibrate` prints: data and reference, the selected level's
  /// parameters ± 1σ, the accuracy table, every diagnostic, the model terms, the bins table.
  std::string summary;
  /// What reading the data and preparing the fit found (one sentence each), and what was read
  /// (a flight log's topic, samples, time span).
  std::vector<std::string> warnings;
  std::vector<std::string> notes;
  /// True when some level is usable (converged, no error diagnostic; SelectBestLevel); else
  /// `refusal` says why, naming the status and what to look at.
  bool usable = false;
  std::string refusal;
  /// The estimator's full results where the fit was a vector or a binned one: each level's
  /// vector fit (alignment covariance, the scalar start; in the order of file.levels), and the
  /// binned fit (every bin's parameters and 1σ). Empty otherwise.
  std::vector<VectorFitResult> vector_levels;
  std::optional<BinnedFitResult> binned;

  const FitResult& Selected() const { return file.Selected(); }
};

/// Reads request.input (LoadDataset with request.data) and runs the job. Throws RequestError for
/// an invalid request, InputError for unreadable data.
CalibrateOutcome RunCalibrate(const CalibrateRequest& request);

/// Runs the job on a data set already read (in memory): `loaded.meta` says how it was read and
/// where its reference comes from (reference_source; kUnknownConstant when data has no
/// reference). request.input and request.data are not used for reading.
CalibrateOutcome RunCalibrate(const CalibrateRequest& request, LoadedDataset loaded);

/// As above on arrays held elsewhere (numpy buffers), read in place for the plain and the
/// every-level fits; a binned or vector fit copies them into a Dataset.
CalibrateOutcome RunCalibrate(const CalibrateRequest& request, const DatasetView& samples,
                              const CalibrationMetadata& meta);

/// The job through partial sums (the data never in one process: magcal.dask): the plain and
/// every-level fits, staged fits and the plausibility checks, with the same outcome as
/// in memory to rounding. The model terms, bins and the vector fit need the samples and are
/// refused (RequestError naming the option).
CalibrateOutcome RunCalibrateFromSums(const CalibrateRequest& request, const SumFunction& sums,
                                      const CalibrationMetadata& meta);

}  // namespace magcal::workflow
