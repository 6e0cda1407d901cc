#pragma once
// The report's figures, each built from a ReportAnalysis (no file access here; see report.h).

#include <optional>
#include <string>

#include "magcal/report/analysis.h"
#include "magcal/report/figure.h"

namespace magcal::report {

/// Size of every report figure (pixels of the PNG).
struct FigureSize {
  int width_px = 1000;
  int height_px = 560;
};

/// (1) |B| over time for the first data set: uncalibrated, after the constant-parameter level,
/// after the time-varying (full) level, and the reference (µT).
Figure MagnitudeFigure(const ReportInput& input, const ReportAnalysis& analysis,
                       FigureSize size = {});
/// (2) The magnitude error |B_cal| − R over time for every level (nT), RMSE in the legend.
Figure ErrorFigure(const ReportInput& input, const ReportAnalysis& analysis, FigureSize size = {});
/// (3) Histogram of the selected level's residuals on the first data set (nT) with the Gaussian
/// of the fitted σ (the calibration's RMSE) and, if stated, of the noise floor.
/// `num_bins` <= 0 chooses ~2·N^(1/3) bins (Rice rule), clamped to [10, 80].
Figure ResidualHistogramFigure(const ReportInput& input, const ReportAnalysis& analysis,
                               FigureSize size = {}, int num_bins = 0);
/// (4) The current-induced bias S·u(t) on each sensor axis (nT); nullopt if no level has S.
std::optional<Figure> CurrentBiasFigure(const ReportInput& input, const ReportAnalysis& analysis,
                                        FigureSize size = {});
/// (5) Directions of the calibrated field on a cylindrical equal-area map (longitude against
/// sin latitude, in the sensor frame), occupied cells shaded.
Figure CoverageFigure(const ReportInput& input, const ReportAnalysis& analysis,
                      FigureSize size = {});
/// (6) RMSE (nT) of every level on every data set, grouped by set; nullopt with one data set.
std::optional<Figure> CrossValidationFigure(const ReportInput& input,
                                            const ReportAnalysis& analysis, FigureSize size = {});

/// Display name of a level: "bias only", "bias + scale", "constant (9)", "full (9 + 3K)".
std::string LevelDisplayName(const FitResult& level);

}  // namespace magcal::report
