#pragma once
// The closed-form start restricted to a sample selection (used by hold-out fits).
#include "magcal/estimation/closed_form.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

ClosedFormResult ClosedFormOnSelection(const Dataset& data, ModelLevel level,
                                       ReferenceMode reference, Eigen::Index max_samples,
                                       const SampleSelection& selection);

}  // namespace magcal::estimation_detail
