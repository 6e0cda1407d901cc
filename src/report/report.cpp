#include "magcal/report/report.h"

#include <filesystem>
#include <fstream>
#include <optional>

#include "magcal/core/error.h"
#include "magcal/report/summary.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw InputError("cannot write the report file", path.string());
}

}  // namespace

bool ReportOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (output_dir.empty()) return fail("the output directory is empty");
  if (figure_size.width_px < 400 || figure_size.height_px < 300) {
    return fail("figures must be at least 400 × 300 pixels");
  }
  if (histogram_bins < 0 || histogram_bins > 1000) return fail("histogram bins must be 0..1000");
  return true;
}

ReportSummary WriteReport(const ReportInput& input, const ReportOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("invalid report options: " + why);
  ReportSummary out;
  out.analysis = Analyze(input);
  const ReportAnalysis& a = out.analysis;

  const fs::path dir(options.output_dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError("cannot create the report directory: " + ec.message(), options.output_dir);
  }

  std::vector<FigureRef> refs;
  auto save = [&](const std::optional<Figure>& figure, const std::string& stem,
                  const std::string& caption) {
    if (!figure) return;
    const bool png = options.write_png || options.write_markdown || options.write_html;
    if (png) {
      figure->SavePng((dir / (stem + ".png")).string());
      out.files.push_back((dir / (stem + ".png")).string());
      refs.push_back({stem + ".png", caption});
    }
    if (options.write_svg) {
      figure->SaveSvg((dir / (stem + ".svg")).string());
      out.files.push_back((dir / (stem + ".svg")).string());
    }
  };
  const FigureSize size = options.figure_size;
  save(MagnitudeFigure(input, a, size), "fig1_magnitude",
       "Figure 1: field magnitude over time, uncalibrated and calibrated, against the reference.");
  save(ErrorFigure(input, a, size), "fig2_error",
       "Figure 2: magnitude error over time for each model level, RMSE in the legend.");
  save(ResidualHistogramFigure(input, a, size, options.histogram_bins), "fig3_histogram",
       "Figure 3: residuals of the selected calibration and the Gaussian of the fitted σ.");
  save(CurrentBiasFigure(input, a, size), "fig4_current_bias",
       "Figure 4: the current-induced bias S·u(t) on each sensor axis.");
  save(CoverageFigure(input, a, size), "fig5_coverage",
       "Figure 5: directions of the calibrated field in the sensor frame (equal-area map).");
  save(CrossValidationFigure(input, a, size), "fig6_crossval",
       "Figure 6: RMSE of every model level on every data set.");

  const Document doc = BuildSummary(input, a, refs);
  if (options.write_markdown) {
    WriteText(dir / "summary.md", doc.ToMarkdown());
    out.files.push_back((dir / "summary.md").string());
  }
  if (options.write_html) {
    WriteText(dir / "summary.html", doc.ToHtml(input.title, dir.string()));
    out.files.push_back((dir / "summary.html").string());
  }
  out.warnings = ReportWarnings(input, a);
  return out;
}

}  // namespace magcal::report
