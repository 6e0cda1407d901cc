#pragma once
// A calibration report in a directory: the figures (PNG and SVG) and the summary
// (summary.md referencing the PNGs, summary.html with them embedded).
//
//   fig1_magnitude    |B| over time: uncalibrated, constant calibration, time-varying, reference
//   fig2_error        magnitude error over time per model level, RMSE in the legend
//   fig3_histogram    residual histogram with the fitted σ and the stated noise floor
//   fig4_current_bias S·u(t) per sensor axis (when a level has S)
//   fig5_coverage     direction coverage of the calibrated field (equal-area map)
//   fig6_crossval     RMSE per data set and level (with two or more data sets)
//   fig7_temperature  residual against the temperature channel (when there is one)
//   fig8_time_shift   RMS residual over the time shift τ, the estimate and ±1σ (with τ)
//   fig9_bins_GROUP   per-bin parameters over the bins with ±1σ (binned calibrations; GROUP
//                     bias, scale, angles or channels)

#include <string>
#include <vector>

#include "magcal/core/progress.h"
#include "magcal/report/analysis.h"
#include "magcal/report/figures.h"

namespace magcal::report {

/// Options of a report. Plain struct with documented defaults.
struct ReportOptions {
  /// Directory the report is written to: created if missing, but not its parents. Everything is
  /// written beside it first and moved in at the end, so a failure leaves nothing behind.
  std::string output_dir = "report";
  /// Replace the report's files (summary.*, fig*.png/svg) if the directory already has them;
  /// false refuses before anything is drawn.
  bool overwrite = false;
  bool write_png = true;  ///< PNGs are always written when an HTML or Markdown summary is
  bool write_svg = true;
  bool write_markdown = true;
  bool write_html = true;
  FigureSize figure_size;  ///< 1000 × 560 px
  /// Histogram bins; 0 chooses ~2·N^(1/3), clamped to [10, 80].
  int histogram_bins = 0;
  /// Called after each figure is drawn (phase "drawing the report", unit "figures", `total`
  /// the figures the report may draw; a figure without data counts as drawn), the last time
  /// with `finished`. Empty (default): none.
  ProgressCallback progress;

  bool IsValid(std::string* why = nullptr) const;
};

/// What was written.
struct ReportSummary {
  std::vector<std::string> files;     ///< every file written, full paths
  std::vector<std::string> warnings;  ///< ReportWarnings(), also in the summary
  ReportAnalysis analysis;            ///< the numbers behind it
};

/// Every file name a report may write (summary.md, summary.html, figN_*.png/svg): checked before
/// anything is drawn, and by callers that must keep their inputs apart from the report's files.
std::vector<std::string> ReportFileNames();

/// Analyses `input` (see Analyze), renders the figures and writes the summaries. Throws
/// InputError for invalid input or options, or a file that cannot be written.
ReportSummary WriteReport(const ReportInput& input, const ReportOptions& options = {});

}  // namespace magcal::report
