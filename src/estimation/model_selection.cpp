#include "magcal/estimation/model_selection.h"

#include <limits>

#include "magcal/core/angles.h"

namespace magcal {

bool IsUsableFit(const FitResult& fit) {
  if (!(fit.summary.status == FitStatus::kConverged ||
        fit.summary.status == FitStatus::kMaxIterations)) {
    return false;
  }
  for (const auto& d : fit.diagnostics) {
    if (d.severity == DiagnosticSeverity::kError) return false;
  }
  return true;
}

int SelectBestLevel(const std::vector<FitResult>& levels) {
  int best = -1;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (!IsUsableFit(levels[i])) continue;
    if (best < 0 || levels[i].bic < levels[static_cast<std::size_t>(best)].bic) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

double AngularAccuracyDeg(double rmse_nT, double field_nT) {
  if (!(field_nT > 0)) return std::numeric_limits<double>::quiet_NaN();
  return rmse_nT / field_nT * kDegPerRad;
}

}  // namespace magcal
