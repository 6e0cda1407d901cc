#pragma once
// The closed-form start restricted to a sample selection (used by hold-out fits).
#include "magcal/estimation/closed_form.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

ClosedFormResult ClosedFormOnSelection(const Dataset& data, ModelLevel level,
                                       ReferenceMode reference, Eigen::Index max_samples,
                                       const SampleSelection& selection);

/// Stride of the start's deterministic subsample of `n_selected` samples (every stride-th
/// selected sample is used).
Eigen::Index ClosedFormStride(Eigen::Index n_selected, ModelLevel level, int num_channels,
                              Eigen::Index max_samples);

}  // namespace magcal::estimation_detail
