#include "magcal/report/summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "magcal/core/angles.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/report/figures.h"

namespace magcal::report {
namespace {

constexpr double kThresholdHeldOutRatio = 2.0;  // held-out RMSE / fit RMSE that draws a warning

std::string Fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  std::string s = buffer;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

const FitResult& Chosen(const ReportInput& input) {
  return input.levels[static_cast<std::size_t>(input.selected)];
}

// Parameter i of the packed vector as shown: name with its unit at the edge, value, 1σ, unit.
struct ParameterRow {
  std::string name, unit;
  double value, sigma;
  int fallback_decimals;
  bool estimated;
};

std::vector<ParameterRow> ParameterRows(const FitResult& fit) {
  const Eigen::VectorXd p = fit.model.Pack();
  const std::vector<std::string> names =
      fit.parameter_names.size() == static_cast<std::size_t>(p.size())
          ? fit.parameter_names
          : SensorModel::ParameterNames(fit.channel_names);
  std::vector<ParameterRow> rows;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    ParameterRow r;
    r.name = names[static_cast<std::size_t>(i)];
    r.value = p(i);
    r.sigma = i < fit.sigma.size() ? fit.sigma(i) : 0.0;
    r.estimated = static_cast<std::size_t>(i) < fit.estimated.size()
                      ? fit.estimated[static_cast<std::size_t>(i)]
                      : true;
    if (i <= param::kC) {
      r.unit = std::string("1");
      r.fallback_decimals = 6;
    } else if (i <= param::kLambda) {
      // Radians inside, degrees at the edges.
      const auto pos = r.name.rfind("_rad");
      if (pos != std::string::npos)
        r.name = r.name.substr(0, pos) + "_deg" + r.name.substr(pos + 4);
      r.value *= kDegPerRad;
      r.sigma *= kDegPerRad;
      r.unit = std::string("deg");
      r.fallback_decimals = 4;
    } else if (i <= param::kBiasZ) {
      r.unit = std::string("nT");
      r.fallback_decimals = 1;
    } else {
      const int k = static_cast<int>((i - param::kFirstS) / 3);
      r.unit = "nT per unit of " + (k < static_cast<int>(fit.channel_names.size())
                                        ? fit.channel_names[static_cast<std::size_t>(k)]
                                        : std::string("channel ") + std::to_string(k));
      r.fallback_decimals = 2;
    }
    rows.push_back(r);
  }
  return rows;
}

std::string ReferenceText(const FitResult& fit) {
  if (fit.reference == ReferenceMode::kUnknownConstant) {
    return "unknown constant, estimated as " + Fixed(fit.reference_nT, 1) + " ± " +
           Fixed(fit.reference_sigma_nT, 1) + " nT";
  }
  return "given per sample";
}

}  // namespace

std::string FormatValue(double value, double sigma, int fallback_decimals, int* decimals) {
  int d = fallback_decimals;
  if (std::isfinite(sigma) && sigma > 0) {
    d = std::clamp(1 - static_cast<int>(std::floor(std::log10(sigma))), 0, 9);
  }
  if (decimals) *decimals = d;
  return Fixed(value, d);
}

std::vector<std::string> ReportWarnings(const ReportInput& input, const ReportAnalysis& analysis) {
  std::vector<std::string> out;
  const FitResult& chosen = Chosen(input);
  const auto sel = static_cast<std::size_t>(input.selected);
  if (!chosen.summary.IsUsable()) {
    out.push_back("The selected " + std::string(ToString(chosen.level)) + " fit did not succeed (" +
                  std::string(ToString(chosen.summary.status)) +
                  "): its parameters should not be used; see the diagnostics.");
  }
  // The fit set's RMSE, to compare held-out sets with.
  double fit_rmse = chosen.rmse_all_nT > 0 ? chosen.rmse_all_nT : chosen.rmse_after_nT;
  for (const DatasetEvaluation& ev : analysis.sets) {
    if (ev.is_fit_set) fit_rmse = ev.rmse_nT[sel];
  }
  for (const DatasetEvaluation& ev : analysis.sets) {
    const double after = ev.rmse_nT[sel];
    if (after >= ev.rmse_raw_nT) {
      out.push_back(
          "On " + ev.name + " the calibration does not reduce the magnitude error (" +
          Fixed(ev.rmse_raw_nT, 1) + " nT uncalibrated, " + Fixed(after, 1) +
          " nT calibrated): the calibration does not carry over to this set (a fit the data "
          "could not support, see the diagnostics; or another sensor, configuration, "
          "channel or unit).");
    } else if (!ev.is_fit_set && fit_rmse > 0 && after > kThresholdHeldOutRatio * fit_rmse) {
      out.push_back("On " + ev.name + " the RMSE is " + Fixed(after / fit_rmse, 1) +
                    " times the fit's (" + Fixed(after, 1) + " vs " + Fixed(fit_rmse, 1) +
                    " nT, threshold " + Fixed(kThresholdHeldOutRatio, 1) +
                    "×): the parameters do not carry over well; fit on more varied data or "
                    "check for a change of the sensor's environment.");
    }
  }
  if (analysis.coverage.occupied_fraction() < 0.25) {
    out.push_back("The calibrated field points into only " +
                  Fixed(100 * analysis.coverage.occupied_fraction(), 0) + " % of the " +
                  std::to_string(analysis.coverage.num_cells()) +
                  " equal-area directions (figure 5): scale and non-orthogonality are poorly "
                  "determined; rotate the sensor through more attitudes.");
  }
  return out;
}

namespace {

/// Title and the facts of the calibration and the data sets.
void AddFacts(const ReportInput& input, const ReportAnalysis& analysis, const FitResult& chosen,
              Document* out) {
  Document& doc = *out;
  doc.Heading(1, input.title);
  std::vector<std::string> facts;
  if (!input.calibration_source.empty())
    facts.push_back("Calibration: " + input.calibration_source);
  facts.push_back("Selected model level: " + std::string(ToString(chosen.level)) + " (" +
                  LevelDisplayName(chosen) + "), " + std::to_string(chosen.model.num_parameters()) +
                  " parameters in the model, status " +
                  std::string(ToString(chosen.summary.status)) + " after " +
                  std::to_string(chosen.summary.iterations) + " iterations");
  facts.push_back("Fitted on " + std::to_string(chosen.num_samples) + " samples" +
                  (input.fitted_source.empty() ? "" : " of " + input.fitted_source) +
                  "; reference magnitude " + ReferenceText(chosen));
  std::string sets;
  for (const DatasetEvaluation& ev : analysis.sets) {
    sets +=
        (sets.empty() ? "" : ", ") + ev.name + " (" + std::to_string(ev.num_samples) + " samples)";
  }
  facts.push_back("Data sets in this report: " + sets);
  for (const std::string& note : input.notes) facts.push_back(note);
  doc.List(facts);
}

/// The chosen level's parameters ± 1σ.
void AddParameters(const FitResult& chosen, Document* out) {
  Document& doc = *out;
  doc.Heading(2, "Parameters ± 1σ");
  doc.Paragraph("The " + std::string(ToString(chosen.level)) +
                " level's parameters of raw = T·B + bias + S·u (Foster–Elkaim T; S per telemetry "
                "channel). Parameters this level does not estimate are shown at their nominal "
                "value as \"fixed\".");
  Table params;
  params.header = {"parameter", "value", "1σ", "unit"};
  params.numeric = {false, true, true, false};
  for (const ParameterRow& r : ParameterRows(chosen)) {
    int decimals = r.fallback_decimals;
    const std::string value =
        FormatValue(r.value, r.estimated ? r.sigma : 0.0, r.fallback_decimals, &decimals);
    params.rows.push_back(
        {r.name, value, r.estimated ? Fixed(r.sigma, decimals) : "fixed", r.unit});
  }
  doc.AddTable(std::move(params));
}

/// Accuracy per model level (the calibration's own numbers).
void AddAccuracy(const ReportInput& input, const FitResult& chosen, Document* out) {
  Document& doc = *out;
  doc.Heading(2, "Accuracy per model level");
  doc.Paragraph(
      "RMSE of |B_cal| − reference over the fitted samples (outliers excluded), and the "
      "attitude accuracy it supports: the angle RMSE/|B| at a field of 20 µT and 50 µT.");
  Table acc;
  acc.header = {"model level",          "parameters",           "status", "RMSE (nT)",
                "angle at 20 µT (deg)", "angle at 50 µT (deg)", "BIC",    "selected"};
  acc.numeric = {false, true, false, true, true, true, true, false};
  {
    const double before = chosen.rmse_before_nT;
    acc.rows.push_back({"uncalibrated", "0", "", Fixed(before, 1),
                        Fixed(AngularAccuracyDeg(before, 20000.0), 2),
                        Fixed(AngularAccuracyDeg(before, 50000.0), 2), "", ""});
  }
  for (std::size_t i = 0; i < input.levels.size(); ++i) {
    const FitResult& f = input.levels[i];
    const long estimated =
        static_cast<long>(std::count(f.estimated.begin(), f.estimated.end(), true));
    acc.rows.push_back({std::string(ToString(f.level)), std::to_string(estimated),
                        std::string(ToString(f.summary.status)), Fixed(f.rmse_after_nT, 1),
                        Fixed(AngularAccuracyDeg(f.rmse_after_nT, 20000.0), 2),
                        Fixed(AngularAccuracyDeg(f.rmse_after_nT, 50000.0), 2), Fixed(f.bic, 1),
                        static_cast<int>(i) == input.selected ? "yes" : ""});
  }
  doc.AddTable(std::move(acc));
}

/// Diagnostics and warnings: the report's, every finding of the selected level, warnings and
/// errors of the others, the solver's message and the outliers.
void AddDiagnostics(const ReportInput& input, const ReportAnalysis& analysis,
                    const FitResult& chosen, Document* out) {
  Document& doc = *out;
  doc.Heading(2, "Diagnostics and warnings");
  std::vector<std::string> items;
  for (const std::string& w : ReportWarnings(input, analysis))
    items.push_back("warning (report): " + w);
  for (std::size_t i = 0; i < input.levels.size(); ++i) {
    const FitResult& f = input.levels[i];
    const bool is_chosen = static_cast<int>(i) == input.selected;
    for (const Diagnostic& d : f.diagnostics) {
      // Every finding of the selected level; warnings and errors of the others.
      if (!is_chosen && d.severity == DiagnosticSeverity::kInfo) continue;
      items.push_back(std::string(ToString(d.severity)) + " (" + std::string(ToString(f.level)) +
                      ", " + d.code + "): " + d.message);
    }
  }
  if (!chosen.summary.message.empty()) {
    items.push_back("solver (" + std::string(ToString(chosen.level)) +
                    "): " + chosen.summary.message);
  }
  if (!chosen.outliers.empty()) {
    items.push_back(std::to_string(chosen.outliers.size()) +
                    " samples were flagged as outliers by the selected fit.");
  }
  if (items.empty()) items.push_back("No diagnostics.");
  doc.List(items);
}

/// Cross-validation: every level on every data set.
void AddCrossValidation(const ReportInput& input, const ReportAnalysis& analysis, Document* out) {
  Document& doc = *out;
  doc.Heading(2, "Cross-validation");
  doc.Paragraph(
      "Every level's parameters applied to every data set: RMSE (nT) of |B_cal| − "
      "reference over all samples (a set without a reference is judged by the spread of "
      "|B_cal| about its mean). \"fit\" marks the set the calibration was fitted on.");
  Table cv;
  cv.header = {"data set", "role", "samples", "uncalibrated (nT)"};
  for (const FitResult& f : input.levels)
    cv.header.push_back(std::string(ToString(f.level)) + " (nT)");
  cv.header.push_back("selected: angle at 50 µT (deg)");
  cv.numeric.assign(cv.header.size(), true);
  cv.numeric[0] = cv.numeric[1] = false;
  for (const DatasetEvaluation& ev : analysis.sets) {
    std::vector<std::string> row = {ev.name, ev.is_fit_set ? "fit" : "held out",
                                    std::to_string(ev.num_samples), Fixed(ev.rmse_raw_nT, 1)};
    for (double v : ev.rmse_nT) row.push_back(Fixed(v, 1));
    row.push_back(Fixed(
        AngularAccuracyDeg(ev.rmse_nT[static_cast<std::size_t>(input.selected)], 50000.0), 2));
    cv.rows.push_back(std::move(row));
  }
  doc.AddTable(std::move(cv));
}

}  // namespace

Document BuildSummary(const ReportInput& input, const ReportAnalysis& analysis,
                      const std::vector<FigureRef>& figures) {
  const FitResult& chosen = Chosen(input);
  Document doc;
  AddFacts(input, analysis, chosen, &doc);
  AddParameters(chosen, &doc);
  AddAccuracy(input, chosen, &doc);
  AddDiagnostics(input, analysis, chosen, &doc);
  AddCrossValidation(input, analysis, &doc);
  if (!figures.empty()) {
    doc.Heading(2, "Figures");
    for (const FigureRef& f : figures) doc.Image(f.png_path, f.caption);
  }
  return doc;
}

}  // namespace magcal::report
