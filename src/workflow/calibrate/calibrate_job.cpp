#include "magcal/workflow/calibrate/calibrate_job.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>
#include <utility>

#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/estimation/vector_calibration.h"
#include "magcal/workflow/calibrate/calibration_summary.h"
#include "magcal/workflow/calibrate/plausibility.h"
#include "magcal/workflow/calibrate/staged_fit.h"
#include "magcal/workflow/file/calibration_bins.h"
#include "spaced_median.h"

namespace magcal::workflow {
namespace {

/// The fit options of a request for data with `channels`, `reference` the data's reference
/// mode; the staged fit's record and warnings beside them.
struct PreparedFit {
  FitOptions fit;
  StagedFitRecord staged;
  std::vector<std::string> warnings;
};

int ThreadsOf(int requested) {
  if (requested > 0) return requested;
  return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 256u));
}

FixRequest ParseFix(const CalibrateRequest& r) {
  try {
    return ParseFixItems(r.fix);
  } catch (const InputError& e) {
    throw RequestError("fix", e.message());
  }
}

/// The prior and the held parameters; unknown names are refused listing the valid ones.
void PrepareStaged(const CalibrateRequest& r, const std::vector<std::string>& channels,
                   const std::vector<std::string>& channel_units, PreparedFit* p) {
  if (!r.staged()) return;
  const FixRequest fix = ParseFix(r);
  const std::vector<std::string> unknown = UnknownFixedNames(fix, channels);
  if (!unknown.empty()) {
    std::string valid = "scale, angles, shape, bias, channels";
    for (const auto& n : FixableParameterNames(channels)) valid += ", " + n;
    throw RequestError("fix", "'" + unknown.front() +
                                  "' is neither a parameter group nor a parameter of this model; "
                                  "valid: " +
                                  valid);
  }
  StagedFit st =
      r.prior_calibration
          ? PrepareStagedFit(&*r.prior_calibration, r.prior.empty() ? "the prior" : r.prior, fix,
                             channels, channel_units, &p->fit)
          : PrepareStagedFit(r.prior, fix, channels, channel_units, &p->fit);
  p->staged = std::move(st.record);
  p->warnings = std::move(st.warnings);
}

PreparedFit Prepare(const CalibrateRequest& r, const CalibrationMetadata& meta, int channels,
                    bool has_reference) {
  // The calibration file names each S column by its channel: two of one name could not be read
  // back (nor told apart by apply).
  const std::vector<std::string>& names = meta.channel_names;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (std::find(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(i), names[i]) !=
        names.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw RequestError(
          "aux", "channel '" + names[i] + "' is given twice: each channel needs its own name");
    }
  }
  PreparedFit p;
  p.fit = r.fit;
  p.fit.prior.reset();
  p.fit.hold = {};
  p.fit.fixed.clear();
  p.fit.level = r.FitLevel(channels);
  p.fit.reference = has_reference && meta.reference_source != ReferenceSource::kUnknownConstant
                        ? ReferenceMode::kGiven
                        : ReferenceMode::kUnknownConstant;
  p.fit.num_threads = ThreadsOf(r.fit.num_threads);
  PrepareStaged(r, meta.channel_names, meta.channel_units, &p);
  std::string why;
  if (!p.fit.IsValid(&why)) throw RequestError(r.staged() ? "fix" : "options", why);
  return p;
}

/// The vector fit (one level or the ladder), on a data set with its attitude.
std::vector<VectorFitResult> FitVector(const CalibrateRequest& r, const LoadedDataset& loaded,
                                       const FitOptions& fit) {
  if (loaded.attitude.size() == 0) {
    throw RequestError("vector", "needs the attitude of each sample (`attitude_columns`)");
  }
  VectorFitOptions vo;
  vo.scalar = fit;
  vo.mismatch_ratio = r.vector_mismatch_ratio;
  vo.noise_ratio = r.vector_noise_ratio;
  std::string why;
  if (!vo.IsValid(&why)) throw RequestError("vector", why);
  if (!r.every_level()) return {CalibrateVector(loaded.data, loaded.attitude, vo)};
  return CompareVectorLevels(loaded.data, loaded.attitude, vo);
}

/// The binned fit; the bin column was taken out of the channels (`column`).
BinnedFitResult FitBinned(const CalibrateRequest& r, const LoadedDataset& loaded,
                          const Eigen::VectorXd& column, const FitOptions& fit) {
  BinSpec spec;
  if (!r.bins.empty()) {
    spec = BinSpec::Parse(r.bins);
  } else {
    spec.kind = BinKind::kColumn;
    spec.column = r.bin_column.empty() ? "bins" : r.bin_column;
  }
  BinnedFitOptions bo;
  bo.fit = fit;
  bo.per_bin = ParseParameterGroups(r.per_bin);
  bo.min_samples_per_parameter = r.bin_min_samples_per_parameter;
  std::string why;
  if (!bo.IsValid(&why)) throw RequestError("per_bin", why);
  const BinAssignment bins = AssignDatasetBins(loaded.data, spec, column);
  return CalibrateBinned(loaded.data, bins, bo);
}

/// The σ² to refit with for the noise bias, or 0 when there is nothing to correct: the residual
/// variance of the best usable level with a given reference, if it is the data's own level
/// (DefaultLevel: below it the residual is misfit) and the scale bias σ²/R² it implies exceeds
/// kNoiseBiasSignificance of the smallest scale-factor 1σ.
double NoiseVarianceToCorrect(const CalibrateRequest& r, const std::vector<FitResult>& levels,
                              double reference_rms_nT) {
  if (!r.correct_noise_bias || !(reference_rms_nT > 0)) return 0.0;
  const int best = SelectBestLevel(levels);
  if (best < 0) return 0.0;
  const FitResult& f = levels[static_cast<std::size_t>(best)];
  if (f.reference != ReferenceMode::kGiven || f.noise_variance_nT2 > 0) return 0.0;
  // Below the data's own level the residual is misfit, not noise: no correction from it.
  if (f.level != DefaultLevel(f.model.num_channels())) return 0.0;
  double scale_sigma = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (static_cast<std::size_t>(i) < f.estimated.size() &&
        f.estimated[static_cast<std::size_t>(i)] && f.sigma.size() > i && f.sigma[i] > 0) {
      scale_sigma = std::min(scale_sigma, f.sigma[i]);
    }
  }
  if (!std::isfinite(scale_sigma)) return 0.0;  // no scale factor fitted: no scale bias
  const double variance = f.rmse_after_nT * f.rmse_after_nT;
  const double bias = variance / (reference_rms_nT * reference_rms_nT);
  return bias > CalibrateRequest::kNoiseBiasSignificance * scale_sigma ? variance : 0.0;
}

/// The plain or every-level fit in memory, made again without the noise bias when it matters.
std::vector<FitResult> FitInMemory(const CalibrateRequest& r, const DatasetView& data,
                                   FitOptions* fit, double reference_rms_nT) {
  const auto run = [&](const FitOptions& o) {
    return r.every_level() ? CompareModelLevels(data, o)
                           : std::vector<FitResult>{Calibrate(data, o)};
  };
  std::vector<FitResult> levels = run(*fit);
  if (const double v = NoiseVarianceToCorrect(r, levels, reference_rms_nT); v > 0) {
    fit->noise_variance_nT2 = v;
    levels = run(*fit);
  }
  return levels;
}

/// The readers' unit checks (DatasetOptions::check_units) for samples given in memory (nT): the
/// median |raw| and the reference.
void CheckUnits(const CalibrateRequest& r, const DatasetView& d) {
  if (!r.data.check_units || d.size() == 0) return;
  const std::string source(d.source);
  const double median = detail::MedianOfSpaced(
      static_cast<std::size_t>(d.size()),
      [&](std::size_t j) { return d.raw_nT.col(static_cast<Eigen::Index>(j)).norm(); });
  io::CheckFieldMagnitude(median, io::FieldUnit::kNanotesla, 0.0, source);
  CheckReferenceUnit(r.data, d, source);
}

/// The unit checks through the sums (no median there): the mean |raw| and the RMS reference.
void CheckUnitsFromSums(const CalibrateRequest& r, const PartialSums& data_pass,
                        const DataSpread& spread) {
  if (!r.data.check_units || data_pass.count == 0) return;
  const double n = static_cast<double>(data_pass.count);
  io::CheckFieldMagnitude(data_pass.sum_raw_norm_nT / n, io::FieldUnit::kNanotesla, 0.0,
                          "the partitions");
  CheckReferenceUnit(r.data, spread.reference_rms_nT, "the partitions");
}

/// Plausibility, the calibration file, the summary and the usable decision.
CalibrateOutcome Finish(const CalibrateRequest& r, const DataSpread& spread,
                        const CalibrationMetadata& meta, std::vector<FitResult> levels,
                        std::optional<CalibrationBins> bins, PreparedFit prepared) {
  AddPlausibilityDiagnostics(spread, meta, &levels, r.data.check_units);
  CalibrateOutcome out;
  out.file = MakeCalibrationFile(meta, std::move(levels), r.every_level() ? -1 : 0);
  out.file.meta.staged = std::move(prepared.staged);
  out.file.bins = std::move(bins);
  out.warnings = std::move(prepared.warnings);
  out.summary = FormatCalibrationSummary(out.file) + FormatModelTerms(out.file.Selected());
  if (out.file.bins) out.summary += FormatBinsTable(*out.file.bins, out.file.meta.channel_names);
  out.usable = SelectBestLevel(out.file.levels) >= 0;
  if (!out.usable) {
    const FitResult& s = out.file.Selected();
    out.refusal = "the fit was " + std::string(ToString(s.summary.status)) +
                  (s.HasErrors() ? " with errors (see the diagnostics)" : "");
  }
  return out;
}

}  // namespace

CalibrateOutcome RunCalibrate(const CalibrateRequest& request) {
  request.Validate();
  DatasetOptions options = request.data;
  if (!request.bin_column.empty()) {  // read as a channel, taken out before the fit
    options.aux_columns.push_back(request.bin_column);
    if (!options.aux_units.empty()) options.aux_units.push_back("");
  }
  LoadedDataset loaded = LoadDataset(request.input, options);
  std::vector<std::string> warnings = loaded.warnings, notes = loaded.notes;
  CalibrateOutcome out = RunCalibrate(request, std::move(loaded));
  warnings.insert(warnings.end(), out.warnings.begin(), out.warnings.end());
  out.warnings = std::move(warnings);
  out.notes = std::move(notes);
  return out;
}

CalibrateOutcome RunCalibrate(const CalibrateRequest& request, LoadedDataset loaded) {
  request.Validate();
  if (request.input.empty()) CheckUnits(request, loaded.data);  // a reader checked a file's
  Eigen::VectorXd column;
  if (!request.bin_column.empty()) column = TakeChannel(&loaded, request.bin_column);
  if (request.bin_values) {
    if (request.bin_values->size() != loaded.data.size()) {
      throw RequestError("bins", "has " + std::to_string(request.bin_values->size()) +
                                     " values for " + std::to_string(loaded.data.size()) +
                                     " samples");
    }
    column = *request.bin_values;
  }
  loaded.meta.channel_names = loaded.data.aux_names;
  if (loaded.meta.channel_units.size() != loaded.meta.channel_names.size()) {
    loaded.meta.channel_units.resize(loaded.meta.channel_names.size());
  }
  PreparedFit p =
      Prepare(request, loaded.meta, loaded.data.num_channels(), loaded.data.has_reference());
  std::vector<FitResult> levels;
  std::vector<VectorFitResult> vector_levels;
  std::optional<BinnedFitResult> binned;
  std::optional<CalibrationBins> bins;
  const DataSpread spread = DataSpread::Of(loaded.data);
  if (request.vector) {
    vector_levels = FitVector(request, loaded, p.fit);
    for (const VectorFitResult& v : vector_levels) levels.push_back(v.fit);
  } else if (request.binned()) {
    binned = FitBinned(request, loaded, column, p.fit);
    if (const double v = NoiseVarianceToCorrect(request, {binned->fit}, spread.reference_rms_nT);
        v > 0) {
      for (Eigen::Index i = 0; i < loaded.data.ref_nT.size(); ++i) {
        loaded.data.ref_nT[i] = NoisyMagnitude(loaded.data.ref_nT[i], v);
      }
      binned = FitBinned(request, loaded, column, p.fit);
      binned->fit.noise_variance_nT2 = v;
    }
    levels.push_back(binned->fit);
    bins = CalibrationBins::FromFit(*binned);
  } else {
    levels = FitInMemory(request, loaded.data, &p.fit, spread.reference_rms_nT);
  }
  CalibrateOutcome out =
      Finish(request, spread, loaded.meta, std::move(levels), std::move(bins), std::move(p));
  // The plausibility findings in the estimator's results too.
  for (std::size_t i = 0; i < vector_levels.size() && i < out.file.levels.size(); ++i) {
    vector_levels[i].fit = out.file.levels[i];
  }
  if (binned) binned->fit = out.file.levels.front();
  out.vector_levels = std::move(vector_levels);
  out.binned = std::move(binned);
  return out;
}

CalibrateOutcome RunCalibrate(const CalibrateRequest& request, const DatasetView& samples,
                              const CalibrationMetadata& meta) {
  if (request.vector || request.binned()) {
    LoadedDataset loaded;
    loaded.data = samples.ToDataset();
    loaded.meta = meta;
    return RunCalibrate(request, std::move(loaded));
  }
  request.Validate();
  CheckUnits(request, samples);
  CalibrationMetadata m = meta;
  m.channel_names = samples.aux_names;
  m.channel_units.resize(m.channel_names.size());
  PreparedFit p = Prepare(request, m, samples.num_channels(), samples.has_reference());
  const DataSpread spread = DataSpread::Of(samples);
  std::vector<FitResult> levels = FitInMemory(request, samples, &p.fit, spread.reference_rms_nT);
  return Finish(request, spread, m, std::move(levels), std::nullopt, std::move(p));
}

CalibrateOutcome RunCalibrateFromSums(const CalibrateRequest& request, const SumFunction& sums,
                                      const CalibrationMetadata& meta) {
  request.Validate();
  const char* needs_samples = request.vector                           ? "vector"
                              : request.binned()                       ? "bins"
                              : request.fit.estimate_time_shift        ? "time_shift"
                              : request.fit.estimate_temperature_scale ? "temperature_scale"
                              : request.fit.estimate_bias_drift        ? "drift"
                                                                       : nullptr;
  if (needs_samples != nullptr) {
    throw RequestError(needs_samples,
                       "is not fitted through partial sums yet: it needs the samples in one "
                       "process (the time shift interpolates neighbouring samples that cross "
                       "chunk boundaries); fit it in memory (magcal.calibrate)");
  }
  const bool has_reference = meta.reference_source != ReferenceSource::kUnknownConstant;
  const int k = static_cast<int>(meta.channel_names.size());
  PreparedFit p = Prepare(request, meta, k, has_reference);
  SumRequest data_pass;
  data_pass.pass = SumPass::kData;
  data_pass.level = p.fit.level;
  data_pass.reference = p.fit.reference;
  data_pass.num_channels = k;
  const PartialSums data_sums = sums(data_pass);
  const DataSpread spread = DataSpread::Of(data_sums);
  CheckUnitsFromSums(request, data_sums, spread);
  const auto fit = [&](const FitOptions& o) {
    return request.every_level()
               ? CompareModelLevelsFromSums(sums, meta.channel_names, o)
               : std::vector<FitResult>{CalibrateFromSums(sums, meta.channel_names, o)};
  };
  std::vector<FitResult> levels = fit(p.fit);
  if (const double v = NoiseVarianceToCorrect(request, levels, spread.reference_rms_nT); v > 0) {
    p.fit.noise_variance_nT2 = v;  // the chunks read R + σ²/R (AccumulateChunk)
    levels = fit(p.fit);
    for (FitResult& l : levels) l.noise_variance_nT2 = v;
  }
  return Finish(request, spread, meta, std::move(levels), std::nullopt, std::move(p));
}

}  // namespace magcal::workflow
