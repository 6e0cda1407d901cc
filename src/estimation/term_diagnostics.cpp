#include "term_diagnostics.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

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

bool Parts(const Dataset& data, const FitResult& fit, const TermSetup& terms,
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

}  // namespace

TermSetup TermSetupOf(const Dataset& data, const FitOptions& options, const FitResult& fit) {
  TermSetup t;
  if (options.estimate_time_shift) t.time_s = &data.time_s;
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

void DiagnoseTerms(const Dataset& data, const SampleSelection& sel, const FitOptions& opt,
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
  Eigen::VectorXd u(k), u_dot(k), mean_theta = Eigen::VectorXd::Zero(k);
  // θ̄ per candidate channel (the score is taken about the mean).
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (!sel.Uses(i)) continue;
    if (!temp_channels.empty()) mean_theta += data.aux.col(i);
    ++n;
  }
  if (n == 0) return;
  mean_theta /= static_cast<double>(n);
  double ss = 0.0, lag_rg = 0.0, lag_gg = 0.0;
  std::vector<Eigen::Vector3d> t_rg(temp_channels.size(), Eigen::Vector3d::Zero());
  std::vector<Eigen::Matrix3d> t_gg(temp_channels.size(), Eigen::Matrix3d::Zero());
  Eigen::Index used = 0;
  SampleParts sp;
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (!sel.Uses(i)) continue;
    channels.Channels(i, u.data(), u_dot.data());
    if (lag && !plan.terms.time_shift()) {  // the derivative of the channels themselves
      InterpolateChannels(data, data.time_s, i, data.time_s[i], nullptr, u_dot.data());
    }
    if (!Parts(data, *res, plan.terms, values, a, i, u.data(), unknown_ref, &sp)) continue;
    ss += sp.r * sp.r;
    ++used;
    if (lag) {
      const double g = sp.w.cwiseProduct(sp.dinv).dot(res->model.s_nT_per_unit * u_dot);
      lag_rg += sp.r * g;
      lag_gg += g * g;
    }
    for (std::size_t c = 0; c < temp_channels.size(); ++c) {
      const double dtheta = u[temp_channels[c]] - mean_theta[temp_channels[c]];
      const Eigen::Vector3d g = -sp.w.cwiseProduct(sp.zp) * dtheta;
      t_rg[c] += sp.r * g;
      t_gg[c] += g * g.transpose();
    }
  }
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
