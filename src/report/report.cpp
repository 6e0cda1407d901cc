#include "magcal/report/report.h"

#include <stdlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "magcal/core/error.h"
#include "magcal/report/summary.h"
#include "magcal/report/term_figures.h"

namespace magcal::report {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw InputError("cannot write the report file", path.string());
}


fs::path ReportDir(const std::string& name) {
  fs::path p = fs::path(name).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();  // "dir/" -> "dir"
  return p;
}

// The target is a directory or absent, its parent exists (it is not created, as no command
// creates missing directories), and no report file in it would be replaced without `overwrite`.
void CheckTarget(const fs::path& target, const ReportOptions& options) {
  std::error_code ec;
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw InputError("the directory " + parent.string() +
                         " does not exist (magcal does not create missing parents)",
                     options.output_dir);
  }
  if (fs::exists(fs::symlink_status(target, ec)) && !fs::is_directory(target, ec)) {
    throw InputError("exists and is not a directory", options.output_dir);
  }
  if (options.overwrite) return;
  for (const std::string& name : ReportFileNames()) {
    if (fs::exists(fs::symlink_status(target / name, ec))) {
      throw InputError("already holds " + name +
                           " from an earlier report: choose another directory or use --force to "
                           "replace the report's files",
                       options.output_dir);
    }
  }
}

// A temporary directory beside `target`, removed with its contents unless released.
class StagingDir {
 public:
  explicit StagingDir(const fs::path& target) {
    const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::string templ = (parent / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
    if (::mkdtemp(templ.data()) == nullptr) {
      throw InputError(std::string("cannot create a directory beside the report: ") +
                           std::strerror(errno),
                       target.string());
    }
    path_ = templ;
  }
  ~StagingDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Moves every file of `stage` into `target` (created if absent, without parents). On failure
// the files moved so far and a directory created here are removed again.
std::vector<std::string> MoveInto(const fs::path& stage, const fs::path& target, bool overwrite) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(stage)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::error_code ec;
  const bool created = fs::create_directory(target, ec);
  if (ec) {
    throw InputError("cannot create the report directory: " + ec.message(), target.string());
  }
  std::vector<std::string> moved;
  for (const std::string& name : names) {
    const fs::path to = target / name;
    if (!overwrite && fs::exists(fs::symlink_status(to, ec))) {
      ec = std::make_error_code(std::errc::file_exists);
    } else {
      fs::rename(stage / name, to, ec);
    }
    if (ec) {
      const std::string why = ec.message();
      for (const std::string& m : moved) fs::remove(m, ec);
      if (created) fs::remove(target, ec);
      throw InputError("cannot move " + name + " into the report directory: " + why,
                       target.string());
    }
    moved.push_back(to.string());
  }
  return moved;
}

}  // namespace

std::vector<std::string> ReportFileNames() {
  std::vector<std::string> names = {"summary.md", "summary.html"};
  for (const char* stem : {"fig1_magnitude", "fig2_error", "fig3_histogram", "fig4_current_bias",
                           "fig5_coverage", "fig6_crossval", "fig7_temperature",
                           "fig8_time_shift", "fig9_bins_bias", "fig9_bins_scale",
                           "fig9_bins_angles", "fig9_bins_channels"}) {
    names.push_back(std::string(stem) + ".png");
    names.push_back(std::string(stem) + ".svg");
  }
  return names;
}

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
  // Everything is written to a staging directory beside the target and moved into it at the
  // end, so a failure leaves nothing behind; existing files are replaced only with `overwrite`.
  const fs::path target = ReportDir(options.output_dir);
  CheckTarget(target, options);
  ReportSummary out;
  out.analysis = Analyze(input);
  const ReportAnalysis& a = out.analysis;

  StagingDir stage(target);
  const fs::path& dir = stage.path();

  std::vector<FigureRef> refs;
  const std::vector<std::string> bin_groups = BinFigureGroups(input);
  Progress report;
  report.phase = "drawing the report";
  report.unit = "figures";
  report.total = 8 + bin_groups.size();
  auto save = [&](const std::optional<Figure>& figure, const std::string& stem,
                  const std::string& caption) {
    const bool png = options.write_png || options.write_markdown || options.write_html;
    if (figure && png) {
      figure->SavePng((dir / (stem + ".png")).string());
      out.files.push_back((dir / (stem + ".png")).string());
      refs.push_back({stem + ".png", caption});
    }
    if (figure && options.write_svg) {
      figure->SaveSvg((dir / (stem + ".svg")).string());
      out.files.push_back((dir / (stem + ".svg")).string());
    }
    ++report.done;
    report.finished = report.done == report.total;
    if (options.progress) options.progress(report);
  };
  const FigureSize size = options.figure_size;
  save(MagnitudeFigure(input, a, size), "fig1_magnitude",
       "Figure 1: field magnitude over time, uncalibrated and calibrated, against the reference.");
  save(ErrorFigure(input, a, size), "fig2_error",
       "Figure 2: magnitude error over time for each model level, RMSE in the legend.");
  save(ResidualHistogramFigure(input, a, size, options.histogram_bins), "fig3_histogram",
       "Figure 3: residuals of the selected calibration and the Gaussian of the fitted σ.");
  save(CurrentBiasFigure(input, a, size), "fig4_current_bias",
       "Figure 4: each channel's contribution to the current-induced bias, and the total |S·u|.");
  save(CoverageFigure(input, a, size), "fig5_coverage",
       "Figure 5: directions of the calibrated field in the sensor frame (equal-area map).");
  save(CrossValidationFigure(input, a, size), "fig6_crossval",
       "Figure 6: RMSE of every model level on every data set.");
  save(TemperatureResidualFigure(input, a, size), "fig7_temperature",
       "Figure 7: magnitude residual against the temperature channel, with its mean per "
       "temperature bin (and without the temperature scale k when k was fitted).");
  save(TimeShiftProfileFigure(input, size), "fig8_time_shift",
       "Figure 8: RMS residual of the closed-form start over the time shift τ, the refined "
       "estimate and its ±1σ.");
  for (const std::string& group : bin_groups) {
    save(BinParametersFigure(input, group, size), "fig9_bins_" + group,
         "Figure 9 (" + group + "): the per-bin " + group + " parameters over the bins with "
         "their ±1σ.");
  }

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
  out.files = MoveInto(stage.path(), target, options.overwrite);
  return out;
}

}  // namespace magcal::report
