#pragma once
// The report's text: calibration, parameters ± 1σ, the accuracy table per model level (RMSE and
// the angular accuracy it supports at 20 µT and 50 µT), diagnostics and warnings, and the
// cross-validation table, built as a Document (Markdown and HTML share it).

#include <string>
#include <vector>

#include "magcal/report/analysis.h"
#include "magcal/report/document.h"

namespace magcal::report {

/// A figure file (PNG, relative to the summary's directory) and its caption.
struct FigureRef {
  std::string png_path;
  std::string caption;
};

/// Findings of the report itself (beyond the calibration's diagnostics), e.g. a held-out set
/// whose RMSE is much worse than the fit's, in words a user can act on.
std::vector<std::string> ReportWarnings(const ReportInput& input, const ReportAnalysis& analysis);

/// The summary document. Numbers of the calibration are printed from `input.levels` as they are
/// (rounded only); numbers of the data sets come from `analysis`.
Document BuildSummary(const ReportInput& input, const ReportAnalysis& analysis,
                      const std::vector<FigureRef>& figures);

/// `value` with the decimals that show `sigma` to two significant digits (between 0 and 9;
/// `fallback_decimals` when sigma is 0 or not finite), e.g. (1.23456, 0.0123) -> "1.235" with
/// *decimals = 3. Used for the parameter table.
std::string FormatValue(double value, double sigma, int fallback_decimals, int* decimals = nullptr);

}  // namespace magcal::report
