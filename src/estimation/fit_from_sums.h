#pragma once
// The fit driven by partial sums (partial_sums.h); Calibrate() is this on one in-memory chunk.
#include <string>
#include <vector>

#include "magcal/estimation/partial_sums.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

/// Fits options.level from the sums `sums` returns, on the samples `selection` keeps.
FitResult FitFromSums(const SumFunction& sums, const std::vector<std::string>& channel_names,
                      const FitOptions& options, const SampleSelection& selection);

}  // namespace magcal::estimation_detail
