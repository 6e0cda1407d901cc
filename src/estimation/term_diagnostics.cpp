#include "term_diagnostics.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "diagnostics.h"
#include "magcal/core/format.h"

namespace magcal::estimation_detail {
namespace {

bool LooksLikeTemperature(std::string name) {
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name.find("temp") != std::string::npos || name.find("degc") != std::string::npos;
}

/// Per-sample quantities of the final model: residual r, w = Aᵀn, z' = D⁻¹z, D⁻¹, channels.
struct SampleParts {
  double r = 0.0;
  Eigen::Vector3d w, zp, dinv;
};

bool Parts(const DatasetView& data, const FitResult& fit, const TermSetup& terms,
           const TermValues& values, const Eigen::Matrix3d& a, Eigen::Index i, const double* u,
           bool unknown_ref, SampleParts* out) {
  Eigen::Vector3d z = data.raw_nT.col(i) - fit.model.bias_nT;
  for (int c = 0; c < data.num_channels(); ++c) z -= fit.model.s_nT_per_unit.col(c) * u[c];
  out->dinv.setOnes();
  if (terms.temperature()) {
    const double dt = u[terms.temperature_channel] - terms.temperature_reference_degC;
    for (int j = 0; j < 3; ++j)
      out->dinv[j] = 1.0 / (1.0 + values.temperature_scale_per_degC[j] * dt);
  }
  out->zp = z.cwiseProduct(out->dinv);
  const Eigen::Vector3d v = a * out->zp;
  const double norm = v.norm();
  if (!(norm > 0)) return false;
  out->r = norm - (unknown_ref ? fit.reference_nT : data.ref_nT[i]);
  out->w = a.transpose() * (v / norm);
  return std::isfinite(out->r);
}

/// The scores' sums over a range of samples; ranges add up.
struct ScoreSums {
  double ss = 0.0, lag_rg = 0.0, lag_gg = 0.0;
  std::vector<Eigen::Vector3d> t_rg;
  std::vector<Eigen::Matrix3d> t_gg;
  Eigen::Index used = 0;

  explicit ScoreSums(std::size_t temp_channels)
      : t_rg(temp_channels, Eigen::Vector3d::Zero()),
        t_gg(temp_channels, Eigen::Matrix3d::Zero()) {}
  ScoreSums& operator+=(const ScoreSums& o) {
    ss += o.ss;
    lag_rg += o.lag_rg;
    lag_gg += o.lag_gg;
    for (std::size_t c = 0; c < t_rg.size(); ++c) {
      t_rg[c] += o.t_rg[c];
      t_gg[c] += o.t_gg[c];
    }
    used += o.used;
    return *this;
  }
};

/// What every range of DiagnoseTerms reads (constant while the threads run).
struct ScoreInputs {
  const DatasetView& data;
  const SampleSelection& sel;
  const FitResult& res;
  const ParameterPlan& plan;
  const TermValues& values;
  const TermResidual& channels;
  const Eigen::Matrix3d& a;
  const Eigen::VectorXd& mean_theta;
  const std::vector<int>& temp_channels;
  bool lag, unknown_ref;
};

/// The sums of the lag score (residual against S·u̇) and of each candidate temperature channel
/// (residual against the field times θ - θ̄) over samples [begin, end).
void ScoreRange(const ScoreInputs& in, Eigen::Index begin, Eigen::Index end, ScoreSums* result) {
  // Summed in a local and stored once: the threads' results share cache lines.
  ScoreSums local(in.temp_channels.size());
  ScoreSums* out = &local;
  const int k = in.data.num_channels();
  Eigen::VectorXd u(k), u_dot(k);
  Eigen::Vector3d su;
  SampleParts sp;
  for (Eigen::Index i = begin; i < end; ++i) {
    if (!in.sel.Uses(i)) continue;
    in.channels.Channels(i, u.data(), u_dot.data());
    if (in.lag && !in.plan.terms.time_shift()) {  // the derivative of the channels themselves
      InterpolateChannels(in.data, i, in.data.time_s[i], nullptr, u_dot.data());
    }
    if (!Parts(in.data, in.res, in.plan.terms, in.values, in.a, i, u.data(), in.unknown_ref, &sp))
      continue;
    out->ss += sp.r * sp.r;
    ++out->used;
    if (in.lag) {
      su.noalias() = in.res.model.s_nT_per_unit * u_dot;  // fixed size: no heap temporary
      const double g = sp.w.cwiseProduct(sp.dinv).dot(su);
      out->lag_rg += sp.r * g;
      out->lag_gg += g * g;
    }
    for (std::size_t c = 0; c < in.temp_channels.size(); ++c) {
      const int ch = in.temp_channels[c];
      const Eigen::Vector3d g = -sp.w.cwiseProduct(sp.zp) * (u[ch] - in.mean_theta[ch]);
      out->t_rg[c] += sp.r * g;
      out->t_gg[c] += g * g.transpose();
    }
  }
  *result = std::move(local);
}

/// ScoreRange over every sample, on up to `num_threads` threads (contiguous ranges, added in
/// order; as the normal equations, a range per thread of at least 4096 samples).
ScoreSums Scores(const ScoreInputs& in, int num_threads) {
  const Eigen::Index n = in.data.size();
  const int threads = static_cast<int>(
      std::max<Eigen::Index>(1, std::min<Eigen::Index>(num_threads, n / 4096 + 1)));
  std::vector<ScoreSums> parts(static_cast<std::size_t>(threads),
                               ScoreSums(in.temp_channels.size()));
  {
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) {
      pool.emplace_back(ScoreRange, std::cref(in), n * t / threads, n * (t + 1) / threads,
                        &parts[static_cast<std::size_t>(t)]);
    }
    ScoreRange(in, 0, n / threads, &parts[0]);
    for (auto& th : pool) th.join();
  }
  for (std::size_t t = 1; t < parts.size(); ++t) parts[0] += parts[t];
  return parts[0];
}

}  // namespace

TermSetup TermSetupOf(const DatasetView& data, const FitOptions& options, const FitResult& fit) {
  TermSetup t;
  if (options.estimate_time_shift) t.shift = true;
  if (options.estimate_temperature_scale) {
    t.temperature_channel = ChannelIndex(data, options.temperature_channel);
    t.temperature_reference_degC = fit.temperature_reference_degC;
  }
  return t;
}

TermValues TermValuesOf(const FitResult& fit) {
  TermValues v;
  v.time_shift_s = fit.time_shift_s;
  v.temperature_scale_per_degC = fit.temperature_scale_per_degC;
  return v;
}

void DiagnoseTerms(const DatasetView& data, const SampleSelection& sel, const FitOptions& opt,
                   const ParameterPlan& plan, FitResult* res) {
  namespace th = diagnostic_thresholds;
  const int k = data.num_channels();
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  // The lag test needs channels with a non-zero S and usable times, and τ not estimated.
  const bool lag = k > 0 && !plan.IsFree(plan.layout.Tau()) && TimesUsableForShift(data) &&
                   res->model.s_nT_per_unit.cwiseAbs().maxCoeff() > 0;
  std::vector<int> temp_channels;
  if (!plan.terms.temperature()) {
    for (int c = 0; c < k; ++c) {
      const std::string& name = data.aux_names[static_cast<std::size_t>(c)];
      if (opt.temperature_channel.empty() ? LooksLikeTemperature(name)
                                          : name == opt.temperature_channel) {
        temp_channels.push_back(c);
      }
    }
  }
  if (!lag && temp_channels.empty()) return;
  const TermValues values = TermValuesOf(*res);
  const TermResidual channels(res->model, plan.terms, values, data);
  const Eigen::Matrix3d a = res->model.Correction();
  Eigen::VectorXd mean_theta = Eigen::VectorXd::Zero(k);
  // θ̄ per candidate channel (the score is taken about the mean).
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (!sel.Uses(i)) continue;
    if (!temp_channels.empty()) mean_theta += data.aux.col(i);
    ++n;
  }
  if (n == 0) return;
  mean_theta /= static_cast<double>(n);
  const ScoreInputs in{data, sel,        *res,          plan, values,     channels,
                       a,    mean_theta, temp_channels, lag,  unknown_ref};
  const ScoreSums sums = Scores(in, opt.num_threads);
  const double ss = sums.ss, lag_rg = sums.lag_rg, lag_gg = sums.lag_gg;
  const std::vector<Eigen::Vector3d>& t_rg = sums.t_rg;
  const std::vector<Eigen::Matrix3d>& t_gg = sums.t_gg;
  const Eigen::Index used = sums.used;
  if (used < 10) return;
  const double sigma = std::sqrt(ss / static_cast<double>(used));
  if (lag && lag_gg > 0 && sigma > 0) {
    const double t = lag_rg / (sigma * std::sqrt(lag_gg));
    const double implied_s = -lag_rg / lag_gg;
    if (std::abs(t) > th::kTimeShiftScoreWarn) {
      res->diagnostics.push_back(MakeDiagnostic(
          DiagnosticSeverity::kWarning, "time_shift_suspected",
          "the residual is correlated with the channels' time derivative (score " +
              FormatSignificant(t, 3) + " sigma; it implies a lag of about " +
              FormatSignificant(implied_s, 3) +
              " s): the magnetometer and the telemetry may be offset in time; fit the time "
              "shift (--time-shift)",
          std::abs(t), th::kTimeShiftScoreWarn));
    }
  }
  for (std::size_t c = 0; c < temp_channels.size(); ++c) {
    Eigen::LDLT<Eigen::Matrix3d> ldlt(t_gg[c]);
    if (ldlt.info() != Eigen::Success || !(sigma > 0)) continue;
    const Eigen::Vector3d step = ldlt.solve(t_rg[c]);
    const double chi2 = t_rg[c].dot(step) / (sigma * sigma);
    if (!std::isfinite(chi2) || chi2 <= th::kTemperatureScoreWarn) continue;
    const Eigen::Vector3d k_ppm = -step * 1e6;
    const std::string& name = data.aux_names[static_cast<std::size_t>(temp_channels[c])];
    res->diagnostics.push_back(
        MakeDiagnostic(DiagnosticSeverity::kWarning, "temperature_scale_suspected",
                       "the residual follows channel '" + name +
                           "' times the field (score chi-square " + FormatSignificant(chi2, 3) +
                           " with 3 degrees of freedom; it implies scale coefficients of about (" +
                           FormatSignificant(k_ppm[0], 3) + ", " + FormatSignificant(k_ppm[1], 3) +
                           ", " + FormatSignificant(k_ppm[2], 3) +
                           ") ppm per unit): the scale factors may depend on temperature; fit them "
                           "(--temperature-scale " +
                           name + ")",
                       chi2, th::kTemperatureScoreWarn));
  }
}

}  // namespace magcal::estimation_detail
