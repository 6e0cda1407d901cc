// CalibrateBinned(): checks, the closed-form start per bin, block-eliminated LM, covariance of
// the shared and per-bin parameters, residual statistics and diagnostics.
#include "magcal/estimation/binned_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "binned_problem.h"
#include "diagnostics.h"
#include "magcal/core/error.h"
#include "magcal/core/statistics.h"
#include "magcal/estimation/magnitude_residual.h"

namespace magcal {
namespace estimation_detail {
namespace {

std::string Fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

/// Residuals (nT) of every bin's samples at `st`, bin by bin.
std::vector<double> AllResiduals(const BinnedProblem& pb, const BinnedState& st) {
  std::vector<double> out;
  for (int j = 0; j < pb.num_bins(); ++j) {
    const Dataset& d = pb.bin_data[static_cast<std::size_t>(j)];
    const Eigen::VectorXd ext = st.BinExt(pb, j);
    const Eigen::VectorXd r = MagnitudeResiduals(SensorModel::Unpack(ext.head(pb.np)), d,
                                                 pb.unknown_reference ? ext[pb.np] : 0.0);
    out.insert(out.end(), r.data(), r.data() + r.size());
  }
  return out;
}

double RobustSigmaOf(std::vector<double> r) { return magcal::RobustSigma(std::move(r)); }

/// Refuses bins with too few samples for their own parameters, and too few samples overall.
void CheckBins(const BinnedProblem& pb, const BinAssignment& bins, const BinnedFitOptions& opt,
               FitResult* res) {
  const double pl = static_cast<double>(pb.local.size());
  const int p_total = static_cast<int>(pb.shared.size() + pb.local.size() * pb.bin_data.size());
  for (int j = 0; j < pb.num_bins(); ++j) {
    const double n = static_cast<double>(pb.bin_data[static_cast<std::size_t>(j)].size());
    const double need = std::max(1.0, opt.min_samples_per_parameter * pl);
    if (n < need) {
      res->diagnostics.push_back(
          MakeDiagnostic(DiagnosticSeverity::kError, "too_few_samples",
                         "bin " + bins.bins[static_cast<std::size_t>(j)].label + " has " + Fmt(n) +
                             " samples for its " + Fmt(pl) + " own parameters (need at least " +
                             Fmt(need) + "): use wider bins, fewer per-bin groups, or drop the bin",
                         n, need));
    }
  }
  if (res->num_samples < 2 * p_total) {
    res->diagnostics.push_back(
        MakeDiagnostic(DiagnosticSeverity::kError, "too_few_samples",
                       std::to_string(res->num_samples) + " samples cannot determine the " +
                           std::to_string(p_total) + " parameters of the binned fit",
                       static_cast<double>(res->num_samples), 2.0 * p_total));
  }
}

/// Scatters the covariance blocks into the shared result and each bin's packed covariance.
void FillBinnedCovariance(const BinnedProblem& pb, const BlockCovariance& cov,
                          BinnedFitResult* out) {
  const int np = pb.np;
  FitResult& fit = out->fit;
  auto shared_index = [&](std::size_t c) {
    return pb.free[static_cast<std::size_t>(pb.shared[c])];
  };
  auto local_index = [&](std::size_t c) { return pb.free[static_cast<std::size_t>(pb.local[c])]; };
  Eigen::MatrixXd css = Eigen::MatrixXd::Zero(np, np);
  for (std::size_t a = 0; a < pb.shared.size(); ++a) {
    const int ia = shared_index(a);
    const double var = cov.ss(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(a));
    if (ia == np) fit.reference_sigma_nT = std::sqrt(std::max(0.0, var));
    if (ia >= np) continue;
    for (std::size_t b = 0; b < pb.shared.size(); ++b) {
      const int ib = shared_index(b);
      if (ib < np) css(ia, ib) = cov.ss(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
    }
  }
  fit.covariance = css;
  for (int j = 0; j < np; ++j) fit.sigma[j] = std::sqrt(std::max(0.0, css(j, j)));
  for (int i = 0; i < np; ++i) {
    for (int j = 0; j < np; ++j) {
      if (i != j && fit.sigma[i] > 0 && fit.sigma[j] > 0) {
        fit.correlation(i, j) = css(i, j) / (fit.sigma[i] * fit.sigma[j]);
      }
    }
  }
  for (int j = 0; j < pb.num_bins(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    Eigen::MatrixXd c = css;
    for (std::size_t a = 0; a < pb.local.size(); ++a) {
      const int ia = local_index(a);
      for (std::size_t b = 0; b < pb.local.size(); ++b) {
        c(ia, local_index(b)) =
            cov.ll[jj](static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
      }
      for (std::size_t b = 0; b < pb.shared.size(); ++b) {
        const int ib = shared_index(b);
        if (ib >= np) continue;
        c(ia, ib) = c(ib, ia) =
            cov.ls[jj](static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
      }
    }
    out->bins[jj].covariance = c;
    out->bins[jj].sigma = c.diagonal().cwiseMax(0.0).cwiseSqrt();
  }
}

/// RMSEs, BIC, outliers and coverage of the final models; the bins' RMSE.
void FillBinnedStatistics(const BinnedProblem& pb, const BinnedState& st, const FitOptions& opt,
                          int p_total, BinnedFitResult* out) {
  FitResult& fit = out->fit;
  const double limit = opt.outlier_threshold_sigma * RobustSigmaOf(AllResiduals(pb, st));
  double ss_all = 0, ss_in = 0, ss_before = 0;
  Eigen::Index n_in = 0;
  CoverageAccumulator coverage;
  for (int j = 0; j < pb.num_bins(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const Dataset& d = pb.bin_data[jj];
    const Eigen::VectorXd ext = st.BinExt(pb, j);
    const SensorModel m = SensorModel::Unpack(ext.head(pb.np));
    const double ref_const = pb.unknown_reference ? ext[pb.np] : 0.0;
    const Eigen::VectorXd r = MagnitudeResiduals(m, d, ref_const);
    double ss_bin = 0.0;
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      const double ref = pb.unknown_reference ? ref_const : d.ref_nT[i];
      const double before = d.raw_nT.col(i).norm() - ref;
      ss_before += before * before;
      if (!std::isfinite(r[i])) continue;
      ss_bin += r[i] * r[i];
      if (limit > 0 && std::abs(r[i]) > limit) {
        fit.outliers.push_back(pb.index[jj][static_cast<std::size_t>(i)]);
      } else {
        ss_in += r[i] * r[i];
        ++n_in;
      }
      if (i % 7 == 0) coverage.Add(m.Correct(d.raw_nT.col(i), d.aux.col(i)));
    }
    ss_all += ss_bin;
    out->bins[jj].rmse_nT =
        std::sqrt(ss_bin / static_cast<double>(std::max<Eigen::Index>(1, d.size())));
  }
  std::sort(fit.outliers.begin(), fit.outliers.end());
  const double nn = static_cast<double>(std::max<Eigen::Index>(1, fit.num_samples));
  fit.rmse_all_nT = std::sqrt(ss_all / nn);
  fit.rmse_after_nT = std::sqrt(ss_in / static_cast<double>(std::max<Eigen::Index>(1, n_in)));
  fit.rmse_before_nT = std::sqrt(ss_before / nn);
  fit.bic = Bic(ss_all, nn, p_total);
  CheckCoverage(coverage.Result(), &fit.diagnostics);
  if (!fit.outliers.empty()) {
    const double frac = static_cast<double>(fit.outliers.size()) / nn;
    fit.diagnostics.push_back(MakeDiagnostic(
        frac > diagnostic_thresholds::kOutlierFractionWarn ? DiagnosticSeverity::kWarning
                                                           : DiagnosticSeverity::kInfo,
        "outliers",
        std::to_string(fit.outliers.size()) + " samples (" + Fmt(100 * frac) +
            " %) have residuals beyond " + Fmt(opt.outlier_threshold_sigma) + " robust sigma (" +
            Fmt(limit) + " nT)",
        frac, diagnostic_thresholds::kOutlierFractionWarn));
  }
}

/// The result's models: each bin's, and the summary model (per-bin values averaged).
void FillModels(const BinnedProblem& pb, const BinnedState& st, const BinAssignment& bins,
                BinnedFitResult* out) {
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(pb.np + 1);
  double weight = 0.0;
  for (int j = 0; j < pb.num_bins(); ++j) {
    const auto jj = static_cast<std::size_t>(j);
    const Eigen::VectorXd ext = st.BinExt(pb, j);
    BinFit& bf = out->bins[jj];
    bf.info = bins.bins[jj];
    bf.info.num_samples = pb.bin_data[jj].size();
    bf.model = SensorModel::Unpack(ext.head(pb.np));
    bf.reference_nT = pb.unknown_reference ? ext[pb.np] : 0.0;
    const double w = static_cast<double>(pb.bin_data[jj].size());
    mean += w * ext;
    weight += w;
  }
  if (weight > 0) mean /= weight;
  out->fit.model = SensorModel::Unpack(mean.head(pb.np));
  if (pb.unknown_reference) out->fit.reference_nT = st.shared_ext[pb.np];
}

void InitBinnedResult(const Dataset& data, const BinnedProblem& pb, const BinnedFitOptions& opt,
                      const BinAssignment& bins, BinnedFitResult* out) {
  FitResult& fit = out->fit;
  const int np = pb.np;
  fit.level = opt.fit.level;
  fit.reference = opt.fit.reference;
  fit.model = SensorModel::Identity(pb.k);
  fit.channel_names = data.aux_names;
  fit.parameter_names = SensorModel::ParameterNames(data.aux_names);
  fit.covariance = Eigen::MatrixXd::Zero(np, np);
  fit.sigma = Eigen::VectorXd::Zero(np);
  fit.correlation = Eigen::MatrixXd::Identity(np, np);
  fit.estimated.assign(static_cast<std::size_t>(np), false);
  out->per_bin.assign(static_cast<std::size_t>(np), false);
  for (int c : pb.shared) {
    const int j = pb.free[static_cast<std::size_t>(c)];
    if (j < np) fit.estimated[static_cast<std::size_t>(j)] = true;
  }
  for (int c : pb.local)
    out->per_bin[static_cast<std::size_t>(pb.free[static_cast<std::size_t>(c)])] = true;
  out->per_bin_groups = opt.per_bin;
  out->spec = bins.spec;
  out->bins.resize(bins.bins.size());
  for (std::size_t j = 0; j < bins.bins.size(); ++j) {
    out->bins[j].info = bins.bins[j];
    out->bins[j].model = SensorModel::Identity(pb.k);
    out->bins[j].sigma = Eigen::VectorXd::Zero(np);
    out->bins[j].covariance = Eigen::MatrixXd::Zero(np, np);
  }
  for (const Dataset& d : pb.bin_data) fit.num_samples += d.size();
}

/// Diagnostics of the refinement and the conditioning.
void DiagnoseBinned(const BinnedLmOutcome& lm, const BlockCovariance& cov, const FitOptions& opt,
                    FitResult* fit) {
  namespace th = diagnostic_thresholds;
  if (lm.summary.status == FitStatus::kMaxIterations) {
    fit->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "convergence",
        "the refinement stopped at max_iterations (" + std::to_string(opt.max_iterations) +
            ") before meeting a tolerance: raise max_iterations, or check the data",
        opt.max_iterations, opt.max_iterations));
  }
  if (cov.condition > th::kConditionWarn) {
    const bool error = cov.condition > th::kConditionError || !cov.ok;
    fit->diagnostics.push_back(MakeDiagnostic(
        error ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning, "conditioning",
        "the binned normal matrix is " +
            std::string(error ? "numerically singular" : "ill conditioned") + " (condition " +
            Fmt(cov.condition) +
            " after diagonal scaling): some bins cannot separate their own parameters from the "
            "shared ones; use wider bins or fewer per-bin groups",
        cov.condition, error ? th::kConditionError : th::kConditionWarn));
  }
  if (!(fit->rmse_after_nT < th::kNoImprovementRatio * fit->rmse_before_nT)) {
    fit->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "no_improvement",
        "the calibration does not improve the magnitude residual (RMSE " +
            Fmt(fit->rmse_before_nT) + " nT -> " + Fmt(fit->rmse_after_nT) + " nT)",
        fit->rmse_after_nT / std::max(fit->rmse_before_nT, 1e-300), th::kNoImprovementRatio));
  }
}

}  // namespace
}  // namespace estimation_detail

bool BinnedFitOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!fit.IsValid(why)) return false;
  if (fit.prior || fit.hold.Any() || !fit.fixed.empty() || fit.estimate_time_shift ||
      fit.estimate_temperature_scale || fit.estimate_bias_drift) {
    return fail(
        "a binned fit supports neither a prior, held or fixed parameters nor the time-shift, "
        "temperature-scale and bias-drift terms (bins and a drift are alternatives)");
  }
  if (fit.start_from_identity) return fail("a binned fit always starts from the closed form");
  if (!(min_samples_per_parameter >= 1.0 && std::isfinite(min_samples_per_parameter))) {
    return fail("min_samples_per_parameter must be at least 1");
  }
  return true;
}

BinnedFitResult CalibrateBinned(const Dataset& data, const BinAssignment& bins,
                                const BinnedFitOptions& options) {
  using namespace estimation_detail;
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("binned fit options: " + why);
  data.Validate();
  const FitOptions& opt = options.fit;
  if (opt.reference == ReferenceMode::kGiven && !data.has_reference()) {
    throw InputError("the data set has no reference magnitude", data.source);
  }
  BinnedProblem pb = MakeBinnedProblem(data, bins, options);
  BinnedFitResult out;
  InitBinnedResult(data, pb, options, bins, &out);
  FitResult& fit = out.fit;
  auto finish = [&](FitStatus status, const std::string& message) {
    fit.summary.status = status;
    if (!message.empty()) fit.summary.message = message;
    fit.summary.time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  CheckBins(pb, bins, options, &fit);
  const bool with_s = opt.level == ModelLevel::kFull && pb.k > 0;
  if (with_s) CheckChannels(ComputeChannelStats(data, {}), data.aux_names, &fit.diagnostics);
  if (fit.HasErrors()) return finish(FitStatus::kRefused, "the data cannot support the model");

  std::vector<std::string> notes;
  const BinnedState start = BinnedStart(pb, opt, &notes);
  for (const std::string& n : notes) {
    fit.diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kInfo, "closed_form_start",
        "the closed-form start failed in " + n + "; that bin starts from the other bins' mean", 0.0,
        0.0));
  }
  if (opt.loss != LossFunction::kSquared && pb.loss_scale_nT == 0.0) {
    pb.loss_scale_nT = 2.5 * std::max(RobustSigmaOf(AllResiduals(pb, start)), 1e-9);
  }
  const BinnedLmOutcome lm = RefineBinned(pb, start, opt);
  fit.summary = lm.summary;
  if (lm.summary.status == FitStatus::kFailed) {
    fit.diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kError, "convergence",
                                             "the refinement failed: " + lm.summary.message, 0, 0));
    return finish(FitStatus::kFailed, "");
  }
  const int p_total = static_cast<int>(pb.shared.size() + pb.local.size() * pb.bin_data.size());
  const double dof = lm.normal.sum_weight - p_total;
  const BlockCovariance cov =
      InvertBlockNormal(lm.normal, dof > 0 ? lm.normal.sum_weighted_r2 / dof : 0.0);
  FillModels(pb, lm.x, bins, &out);
  if (cov.ok) FillBinnedCovariance(pb, cov, &out);
  FillBinnedStatistics(pb, lm.x, opt, p_total, &out);
  DiagnoseBinned(lm, cov, opt, &fit);
  if (fit.HasErrors()) {
    return finish(FitStatus::kRefused,
                  "refused: the data cannot support the binned model (see diagnostics); " +
                      lm.summary.message);
  }
  return finish(lm.summary.status, "");
}

Eigen::VectorXd BinnedResiduals(const BinnedFitResult& fit, const Dataset& data,
                                const std::vector<int>& bin_of) {
  if (static_cast<Eigen::Index>(bin_of.size()) != data.size()) {
    throw InputError("the bin assignment does not match the data", data.source);
  }
  Eigen::VectorXd r = Eigen::VectorXd::Constant(data.size(), std::nan(""));
  const int k = data.num_channels();
  for (std::size_t j = 0; j < fit.bins.size(); ++j) {
    const BinFit& bf = fit.bins[j];
    if (bf.model.num_channels() != k) {
      throw InputError("the binned model has " + std::to_string(bf.model.num_channels()) +
                           " channels but the data set has " + std::to_string(k),
                       data.source);
    }
    const MagnitudeResidual res(bf.model);
    for (Eigen::Index i = 0; i < data.size(); ++i) {
      if (bin_of[static_cast<std::size_t>(i)] != static_cast<int>(j)) continue;
      const double ref = data.has_reference() ? data.ref_nT[i] : bf.reference_nT;
      r[i] = res.Evaluate(data.raw_nT.col(i).data(), k > 0 ? data.aux.col(i).data() : nullptr, ref,
                          nullptr);
    }
  }
  return r;
}

}  // namespace magcal
