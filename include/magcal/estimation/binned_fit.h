#pragma once
// Parameters that change with time: a joint fit of several bins of samples (days, weeks, months,
// passes, data sets; bins.h) in which some parameter groups are estimated per bin and the others
// are shared by all bins — e.g. a bias per day with the shape and the channel coefficients S
// common to the month, as Olsen et al. (Earth Planets Space 72:48, 2020) calibrate CryoSat-2's
// platform magnetometers in monthly bins.
//
// The same magnitude residual as Calibrate(); the normal equations are block-arrow shaped (bins
// do not couple except through the shared parameters) and are solved by block elimination
// (Schur complement of the bin blocks onto the shared block), never as a dense system; the
// covariance of shared and per-bin parameters comes from the same elimination. The start is the
// closed form per bin, with the shared parameters averaged over the bins — no initial guess.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "magcal/core/dataset.h"
#include "magcal/estimation/bins.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {

/// Options of a binned fit. Plain struct with documented defaults.
struct BinnedFitOptions {
  /// Level, reference, loss, iteration limits and threads as for Calibrate(). A prior, held or
  /// fixed parameters and the model terms (time shift, temperature scale) are not supported in a
  /// binned fit (IsValid says so).
  FitOptions fit;
  /// The parameter groups estimated per bin (default: the bias); the level's other parameters
  /// are shared by every bin. Groups the level does not estimate are ignored.
  ParameterGroups per_bin = {false, false, true, false};
  /// A bin needs at least this many samples per parameter it has of its own (default 5);
  /// fewer refuse the fit naming the bin.
  double min_samples_per_parameter = 5.0;

  bool IsValid(std::string* why = nullptr) const;
};

/// One bin's result.
struct BinFit {
  BinInfo info;       ///< label, bounds, samples
  SensorModel model;  ///< the complete model in this bin (shared and own parameters)
  /// 9 + 3K: 1σ of each packed parameter of this bin's model (shared ones: the shared σ).
  Eigen::VectorXd sigma;
  /// (9+3K)²: covariance of this bin's model, shared–own cross terms included.
  Eigen::MatrixXd covariance;
  double reference_nT = 0.0;  ///< the unknown constant |B| (kUnknownConstant; shared), else 0
  double rmse_nT = 0.0;       ///< RMS magnitude residual over the bin's samples (nT)
};

/// The result of a binned fit.
struct BinnedFitResult {
  /// The joint fit as one FitResult: status, summary, diagnostics, RMSEs and BIC over all
  /// samples; `model` holds the shared parameters and, for the per-bin ones, their mean over
  /// the bins weighted by the samples (a summary only: apply a bin's own model); `estimated`,
  /// `sigma` and `covariance` cover the shared parameters (per-bin entries zero).
  FitResult fit;
  /// 9 + 3K flags: which packed parameters are estimated per bin.
  std::vector<bool> per_bin;
  ParameterGroups per_bin_groups;  ///< the groups as requested
  BinSpec spec;                    ///< what the bins are
  std::vector<BinFit> bins;        ///< in the order of the BinAssignment's bins
};

/// Fits `options` to `data` with the bins `bins` (bins.bin_of: N entries; a sample in bin −1 is
/// not used). Never throws for numerical trouble (see fit.summary and fit.diagnostics); throws
/// InputError for invalid options, a data set that fails Validate(), or bins that do not match
/// the data.
BinnedFitResult CalibrateBinned(const Dataset& data, const BinAssignment& bins,
                                const BinnedFitOptions& options = {});

/// Magnitude residuals (nT) of `data` under each sample's bin model; samples in no bin (−1)
/// or in a bin the fit does not have give NaN. R from data.ref_nT, or the fit's constant.
Eigen::VectorXd BinnedResiduals(const BinnedFitResult& fit, const Dataset& data,
                                const std::vector<int>& bin_of);

}  // namespace magcal
