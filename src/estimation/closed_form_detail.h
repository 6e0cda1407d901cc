#pragma once
// The closed-form start on a sample selection (used by hold-out fits) and its parts (used by the
// staged and profiled starts).
#include <vector>

#include "magcal/estimation/closed_form.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

enum class MatrixForm { kIdentity, kDiagonal, kFull };

/// What the linear system estimates.
struct LinearSetup {
  MatrixForm form = MatrixForm::kFull;
  bool with_s = false;       ///< S terms (K > 0)
  bool unknown_ref = false;  ///< R unknown constant (solved with R = 1)
  bool identity() const { return form == MatrixForm::kIdentity; }
};

/// The set-up a model level implies.
LinearSetup SetupForLevel(ModelLevel level, ReferenceMode reference, int k);

/// Deterministic subsample of the selected samples, with at least kClosedFormSamplesPerUnknown
/// samples per unknown of the linear system of `level`.
std::vector<Eigen::Index> SubsampleIndices(const DatasetView& data, ModelLevel level,
                                           Eigen::Index max_samples,
                                           const SampleSelection& selection);

/// The closed-form solve on the samples `idx` of `data`.
ClosedFormResult ClosedFormSolve(const DatasetView& data, const std::vector<Eigen::Index>& idx,
                                 const LinearSetup& ls);

ClosedFormResult ClosedFormOnSelection(const DatasetView& data, ModelLevel level,
                                       ReferenceMode reference, Eigen::Index max_samples,
                                       const SampleSelection& selection);

/// Stride of the start's deterministic subsample of `n_selected` samples (every stride-th
/// selected sample is used).
Eigen::Index ClosedFormStride(Eigen::Index n_selected, ModelLevel level, int num_channels,
                              Eigen::Index max_samples);

/// Stride of the start's deterministic subsample of `n_selected` samples (every stride-th
/// selected sample is used).
Eigen::Index ClosedFormStride(Eigen::Index n_selected, ModelLevel level, int num_channels,
                              Eigen::Index max_samples);

}  // namespace magcal::estimation_detail
