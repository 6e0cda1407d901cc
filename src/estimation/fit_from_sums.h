#pragma once
// The fit driven by partial sums (partial_sums.h); Calibrate() is this on one in-memory chunk.
#include <functional>
#include <string>
#include <vector>

#include "magcal/estimation/partial_sums.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

/// Fits options.level from the sums `sums` returns, on the samples `selection` keeps: the plain
/// model, or with a prior, held groups and fixed parameters; throws InputError for the model
/// terms (time shift, temperature scale), which need the data in memory.
FitResult FitFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                      const FitOptions& options, const SampleSelection& selection);

/// AccumulateChunk on a data set its caller has validated (DatasetView::Validate, as Calibrate
/// does first): the kData pass does not check every value again (a pass over all the data,
/// once per fit and hold-out fold).
PartialSums AccumulateValidatedChunk(const DatasetView& chunk, Eigen::Index offset,
                                     const SumRequest& req, int num_threads);

/// A view of `data` whose reference magnitudes are NoisyMagnitude(R, σ²) (FitOptions::
/// noise_variance_nT2): a copy of the N references, every other array the caller's.
class NoisyReference {
 public:
  NoisyReference(const DatasetView& data, double variance_nT2)
      : ref_(data.ref_nT.unaryExpr(
            [variance_nT2](double r) { return NoisyMagnitude(r, variance_nT2); })),
        view_(data.raw_nT, data.aux, data.aux_names,
              DatasetView::SeriesMap(ref_.data(), ref_.size(), Eigen::InnerStride<>(1)),
              data.time_s, data.source) {}
  const DatasetView& view() const { return view_; }

 private:
  Eigen::VectorXd ref_;
  DatasetView view_;
};

/// FitResult::holdout_rmse_nT of a model without terms (a prior and held parameters allowed) over
/// the `num_samples` samples the sums see: each fold fitted from the sums on its blocks, its
/// residuals summed (a kFinal pass) on the other blocks. NaN if a fold cannot be fitted.
double HoldoutRmseFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                           const FitOptions& options, Eigen::Index num_samples);

/// The ladder of CompareModelLevels: options.level's lower levels and itself, in order, each with
/// the terms that act on it; `fit(o)` fits options `o`, `holdout(o)` gives its hold-out RMSE.
std::vector<FitResult> LevelLadder(const FitOptions& options,
                                   const std::function<FitResult(const FitOptions&)>& fit,
                                   const std::function<double(const FitOptions&)>& holdout);

}  // namespace magcal::estimation_detail
