#include "magcal/workflow/calibrate/plausibility.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "magcal/core/format.h"

namespace magcal::workflow {
namespace {

namespace th = plausibility_thresholds;

Diagnostic Make(DiagnosticSeverity s, const char* code, std::string msg, double value,
                double threshold) {
  Diagnostic d;
  d.severity = s;
  d.code = code;
  d.message = std::move(msg);
  d.value = value;
  d.threshold = threshold;
  return d;
}

// The likely cause of a scale factor far from 1, in words.
std::string ScaleCause(double scale, const CalibrationMetadata& meta) {
  struct Ratio {
    double value;
    const char* words;
  };
  const Ratio ratios[] = {{1e3, "1000: nT and uT confused"}, {1e-3, "1/1000: nT and uT confused"},
                          {1e2, "100: nT and mG confused"},  {1e-2, "1/100: nT and mG confused"},
                          {1e5, "1e5: nT and G confused"},   {1e-5, "1e-5: nT and G confused"},
                          {10.0, "10: uT and mG confused"},  {0.1, "1/10: uT and mG confused"}};
  for (const Ratio& r : ratios) {
    if (std::abs(std::log(scale / r.value)) < std::log(1.5)) {
      return "the field unit looks wrong by a factor of " + std::string(r.words) +
             " (the data were read as " + std::string(io::ToString(meta.field_unit)) +
             "; check --units)";
    }
  }
  if (meta.reference_source == ReferenceSource::kModel) {
    return "the reference |B| is probably wrong: check the positions' units (a height in "
           "metres read as km puts the sensor hundreds of km up, where |B| is 10-20 % weaker), "
           "the time base, and the field unit (" +
           std::string(io::ToString(meta.field_unit)) + ")";
  }
  return "check the field unit (" + std::string(io::ToString(meta.field_unit)) +
         ") and the reference magnitude";
}

void CheckScales(const FitResult& r, const CalibrationMetadata& meta,
                 std::vector<Diagnostic>* out) {
  const bool relative = r.reference == ReferenceMode::kUnknownConstant;
  const double base = relative ? r.model.a : 1.0;
  const char* names[] = {"a", "b", "c"};
  const double values[] = {r.model.a, r.model.b, r.model.c};
  double worst = 1.0;
  int worst_i = -1;
  for (int i = relative ? 1 : 0; i < 3; ++i) {
    const double s = values[i] / base;
    if (!(s > 0) || std::abs(std::log(s)) > std::abs(std::log(worst))) {
      worst = s;
      worst_i = i;
    }
  }
  if (worst_i < 0 || !(worst > 0)) return;
  const double dev = std::exp(std::abs(std::log(worst)));
  if (dev <= th::kScaleWarn) return;
  const bool error = dev > th::kScaleError;
  out->push_back(Make(error ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning,
                      "implausible_scale",
                      std::string("scale factor ") + names[worst_i] + (relative ? "/a" : "") +
                          " = " + FormatSignificant(worst, 4) +
                          ", far from 1 (a magnetometer's scale factors are within a few per "
                          "cent of 1): " +
                          ScaleCause(worst, meta),
                      worst, error ? th::kScaleError : th::kScaleWarn));
}

void CheckResidual(const FitResult& r, double field_nT, std::vector<Diagnostic>* out) {
  if (!(field_nT > 0) || !std::isfinite(r.rmse_after_nT)) return;
  const double frac = r.rmse_after_nT / field_nT;
  if (frac <= th::kResidualWarn) return;
  const bool error = frac > th::kResidualError;
  out->push_back(
      Make(error ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning, "large_residual",
           "the residual after calibration (RMSE " + FormatFixed(r.rmse_after_nT, 0) + " nT) is " +
               FormatFixed(100 * frac, 1) + " % of |B| (" + FormatFixed(field_nT, 0) + " nT): " +
               (error ? "the reference magnitude cannot be right for these data"
                      : "the reference magnitude or the model may be wrong") +
               " (check the reference, its positions and times, and the field unit)",
           frac, error ? th::kResidualError : th::kResidualWarn));
}

void CheckExcitation(const FitResult& r, const DataSpread& spread, const CalibrationMetadata& meta,
                     std::vector<Diagnostic>* out) {
  const int k = static_cast<int>(spread.channel_mean.size());
  const int np = r.model.num_parameters();
  const auto fitted = [&](int c) {
    const int first = param::S(c, 0);
    return first < np && static_cast<std::size_t>(first) < r.estimated.size() &&
           r.estimated[static_cast<std::size_t>(first)];
  };
  bool any = false;
  for (int c = 0; c < k; ++c) any = any || fitted(c);
  if (!any) return;
  for (int c = 0; c < k; ++c) {
    if (!fitted(c)) continue;
    const int first = param::S(c, 0);
    const double mean = spread.channel_mean[c], sd = spread.channel_sd[c];
    const double rms = spread.channel_rms[c];
    const double rel = rms > 0 ? sd / rms : 0.0;
    double best_t = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double s = r.model.s_nT_per_unit(a, c);
      const double sig = r.sigma.size() == np ? r.sigma[first + a] : 0.0;
      if (sig > 0) best_t = std::max(best_t, std::abs(s) / sig);
    }
    const std::string name = r.channel_names.size() > static_cast<std::size_t>(c)
                                 ? r.channel_names[static_cast<std::size_t>(c)]
                                 : "u" + std::to_string(c);
    const std::string unit = meta.channel_units.size() > static_cast<std::size_t>(c) &&
                                     !meta.channel_units[static_cast<std::size_t>(c)].empty()
                                 ? " " + meta.channel_units[static_cast<std::size_t>(c)]
                                 : "";
    const std::string what =
        "telemetry channel '" + name + "' barely varies (" + FormatSignificant(mean, 4) + unit +
        " +/- " + FormatSignificant(sd, 4) + unit + ", std/RMS " + FormatFixed(rel, 3) + ")";
    if (rel < th::kExcitationError) {
      out->push_back(Make(DiagnosticSeverity::kError, "weak_excitation",
                          what + ": its S terms cannot be told from the bias, and exported they "
                                 "would be wrong at other values. Fit --level constant (or drop "
                                 "the channel), and fit S on data where it varies (--prior)",
                          rel, th::kExcitationError));
    } else if (rel < th::kExcitationWarn && best_t < th::kSignificance) {
      out->push_back(Make(DiagnosticSeverity::kWarning, "weak_excitation",
                          what + " and none of its S terms is significant (largest |S|/sigma " +
                              FormatFixed(best_t, 1) +
                              "): the S terms are poorly supported; prefer data where it varies",
                          rel, th::kExcitationWarn));
    }
  }
}

/// An unknown constant |B| (in the raw x axis's unit, a = 1) outside the surface field.
void CheckUnknownField(const FitResult& r, const CalibrationMetadata& meta,
                       std::vector<Diagnostic>* out) {
  if (r.reference != ReferenceMode::kUnknownConstant || !(r.reference_nT > 0)) return;
  const double f = r.reference_nT;
  if (f >= th::kSurfaceFieldMin_nT && f <= th::kSurfaceFieldMax_nT) return;
  out->push_back(
      Make(DiagnosticSeverity::kError, "implausible_field",
           "the estimated constant |B| is " + FormatFixed(f / 1000.0, 1) +
               " uT, but the Earth's field at the surface is about 22-67 uT: the field unit or "
               "scale is wrong (read as " +
               std::string(io::ToString(meta.field_unit)) +
               "; check --units / --counts-scale), or the data are not in the Earth's field (a lab "
               "or shielded room: --no-unit-check accepts it, or give the known field with "
               "--ref-constant)",
           f, f < th::kSurfaceFieldMin_nT ? th::kSurfaceFieldMin_nT : th::kSurfaceFieldMax_nT));
}

}  // namespace

DataSpread DataSpread::Of(const DatasetView& data) {
  DataSpread s;
  const Eigen::Index n = data.size();
  const double count = static_cast<double>(std::max<Eigen::Index>(1, n));
  if (data.has_reference()) s.reference_rms_nT = std::sqrt(data.ref_nT.squaredNorm() / count);
  // Two passes over the samples (the storage order), not one per channel.
  const Eigen::Index k = data.aux.rows();
  s.channel_mean = data.aux.rowwise().sum() / count;
  Eigen::VectorXd centred = Eigen::VectorXd::Zero(k), square = Eigen::VectorXd::Zero(k);
  for (Eigen::Index i = 0; i < n; ++i) {
    centred.array() += (data.aux.col(i) - s.channel_mean).array().square();
    square.array() += data.aux.col(i).array().square();
  }
  s.channel_sd = (centred / count).cwiseSqrt();
  s.channel_rms = (square / count).cwiseSqrt();
  return s;
}

DataSpread DataSpread::Of(const PartialSums& data_pass) {
  DataSpread s;
  const double count = static_cast<double>(std::max<Eigen::Index>(1, data_pass.count));
  s.reference_rms_nT = std::sqrt(data_pass.ref_ss / count);
  s.channel_mean = data_pass.channel_mean;
  s.channel_sd = (data_pass.channel_comoment.diagonal() / count).cwiseSqrt();
  s.channel_rms = (s.channel_sd.array().square() + s.channel_mean.array().square()).sqrt();
  return s;
}

void AddPlausibilityDiagnostics(const DataSpread& spread, const CalibrationMetadata& meta,
                                std::vector<FitResult>* levels, bool earth_field) {
  for (FitResult& r : *levels) {
    if (!r.summary.IsUsable()) continue;
    const bool had_errors = r.HasErrors();
    CheckScales(r, meta, &r.diagnostics);
    // With an unknown constant reference, the residual and reference_nT share the raw x axis's
    // unit, so their ratio is still the fraction of |B|.
    const double ref =
        r.reference == ReferenceMode::kUnknownConstant ? r.reference_nT : spread.reference_rms_nT;
    CheckResidual(r, ref, &r.diagnostics);
    CheckExcitation(r, spread, meta, &r.diagnostics);
    if (earth_field) CheckUnknownField(r, meta, &r.diagnostics);
    if (!had_errors && r.HasErrors()) {
      r.summary.status = FitStatus::kRefused;
      r.summary.message = "refused: implausible result or unsupported terms (see diagnostics)";
    }
  }
}

}  // namespace magcal::workflow
