#include "start.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "closed_form_detail.h"
#include "diagnostics.h"
#include "magcal/estimation/closed_form.h"
#include "terms.h"

namespace magcal::estimation_detail {
namespace {

/// What the held parameters let the closed form leave out.
struct StartShape {
  bool s_free = false;     ///< some S coefficient is estimated
  bool shape_held = true;  ///< no shape parameter (a, b, c, angles) is estimated
};

StartShape ShapeOf(const ParameterPlan& plan, int k) {
  StartShape sh;
  for (int j = param::kA; j <= param::kLambda; ++j)
    sh.shape_held = sh.shape_held && !plan.IsFree(j);
  for (int j = param::kFirstS; j < NumParameters(k); ++j) sh.s_free = sh.s_free || plan.IsFree(j);
  return sh;
}

/// The closed-form solve at time shift `tau_s` on the subsample `idx`, mapped back to the
/// extended vector (held values applied). False if the solve failed (message in `out`).
bool SolveAt(const DatasetView& data, const FitOptions& opt, const ParameterPlan& plan,
             const std::vector<Eigen::Index>& idx, double tau_s, Eigen::VectorXd* ext,
             ClosedFormResult* out) {
  const int k = data.num_channels();
  const int np = plan.layout.np;
  const StartShape shape = ShapeOf(plan, k);
  const SensorModel held = SensorModel::Unpack(plan.held_values.head(np));
  TermSetup terms = plan.terms;
  terms.temperature_channel = -1;  // the linear start ignores the temperature scale
  TermValues values;
  values.time_shift_s = tau_s;
  const TermResidual shifted(held, terms, values, data);
  const Eigen::Matrix3d a_held = held.Correction();
  Dataset cf;
  const Eigen::Index ns = static_cast<Eigen::Index>(idx.size());
  cf.raw_nT.resize(3, ns);
  cf.aux.resize(k, ns);
  cf.aux_names = data.aux_names;
  if (data.has_reference()) cf.ref_nT.resize(ns);
  Eigen::VectorXd u(k);
  for (Eigen::Index r = 0; r < ns; ++r) {
    const Eigen::Index i = idx[static_cast<std::size_t>(r)];
    shifted.Channels(i, u.data(), nullptr);
    Eigen::Vector3d y = data.raw_nT.col(i);
    if (!shape.s_free && k > 0) y -= held.s_nT_per_unit * u;
    if (shape.shape_held) y = a_held.triangularView<Eigen::Lower>() * y;
    cf.raw_nT.col(r) = y;
    if (k > 0) cf.aux.col(r) = u;
    if (data.has_reference()) cf.ref_nT[r] = data.ref_nT[i];
  }
  LinearSetup ls = SetupForLevel(opt.level, opt.reference, k);
  ls.with_s = ls.with_s && shape.s_free;
  if (shape.shape_held) ls.form = MatrixForm::kIdentity;
  std::vector<Eigen::Index> all(static_cast<std::size_t>(ns));
  for (Eigen::Index r = 0; r < ns; ++r) all[static_cast<std::size_t>(r)] = r;
  *out = ClosedFormSolve(cf, all, ls);
  if (!out->ok) return false;
  SensorModel m = out->model;
  if (shape.shape_held) {
    const Eigen::Matrix3d t_held = held.ScaleSkew();
    m = held;
    m.bias_nT = t_held * out->model.bias_nT;
    m.s_nT_per_unit = t_held * out->model.s_nT_per_unit;
  }
  if (!shape.s_free) m.s_nT_per_unit = held.s_nT_per_unit;
  ext->head(np) = m.Pack();
  if (opt.reference == ReferenceMode::kUnknownConstant) (*ext)[plan.layout.R()] = out->reference_nT;
  (*ext)[plan.layout.Tau()] = tau_s;
  ApplyHeld(plan, ext);
  if (plan.IsFree(plan.layout.Tau())) (*ext)[plan.layout.Tau()] = tau_s;
  return true;
}

/// RMS magnitude residual (nT) of `ext` on the samples `idx`.
double RmsOn(const DatasetView& data, const ParameterPlan& plan,
             const std::vector<Eigen::Index>& idx, const Eigen::VectorXd& ext, bool unknown_ref) {
  const SensorModel m = SensorModel::Unpack(ext.head(plan.layout.np));
  const TermResidual res(m, plan.terms, TermValues::FromExt(ext, plan.layout), data);
  double ss = 0.0;
  Eigen::Index n = 0;
  for (Eigen::Index i : idx) {
    const double r = res.Evaluate(i, unknown_ref ? ext[plan.layout.R()] : data.ref_nT[i]);
    if (!std::isfinite(r)) continue;
    ss += r * r;
    ++n;
  }
  return n > 0 ? std::sqrt(ss / static_cast<double>(n)) : std::numeric_limits<double>::infinity();
}

/// The best τ of the profile, refined by a parabola through the grid neighbours of the minimum.
double ProfileMinimum(const std::vector<double>& tau, const std::vector<double>& rms) {
  const std::size_t best =
      static_cast<std::size_t>(std::min_element(rms.begin(), rms.end()) - rms.begin());
  if (best == 0 || best + 1 >= tau.size()) return tau[best];
  const double y0 = rms[best - 1] * rms[best - 1], y1 = rms[best] * rms[best],
               y2 = rms[best + 1] * rms[best + 1];
  const double den = y0 - 2 * y1 + y2;
  if (!(den > 0) || !std::isfinite(den)) return tau[best];
  const double h = tau[best + 1] - tau[best];
  return tau[best] + 0.5 * h * (y0 - y2) / den;
}

void AddStartDiagnostic(const ClosedFormResult& start, FitResult* res) {
  if (start.ok && !start.positive_definite) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "closed_form_start",
        "the linear start gave a matrix M that is not positive definite (" + start.message +
            "): the data barely constrain the shape; check coverage and the reference",
        0.0, 0.0));
  } else if (!start.ok) {
    res->diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kWarning, "closed_form_start",
                                              "the closed-form start failed (" + start.message +
                                                  "); refining from the identity model instead",
                                              0.0, 0.0));
  }
}

}  // namespace

Eigen::VectorXd MakeStart(const DatasetView& data, const FitOptions& opt,
                          const SampleSelection& sel, const ParameterPlan& plan,
                          double mean_raw_norm, FitResult* res) {
  const int k = data.num_channels();
  const int np = plan.layout.np;
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  Eigen::VectorXd ext = Eigen::VectorXd::Zero(plan.layout.size());
  ext.head(np) = SensorModel::Identity(k).Pack();
  ext[plan.layout.R()] = unknown_ref ? mean_raw_norm : 0.0;
  ApplyHeld(plan, &ext);
  if (opt.start_from_identity) return ext;
  const bool plain = !opt.prior && !opt.hold.Any() && opt.fixed.empty() && !plan.terms.any();
  if (plain) {  // the plain model: the closed form at the level
    const ClosedFormResult start =
        ClosedFormOnSelection(data, opt.level, opt.reference, kClosedFormMaxSamples, sel);
    AddStartDiagnostic(start, res);
    if (start.ok) {
      ext.head(np) = start.model.Pack();
      if (unknown_ref) ext[plan.layout.R()] = start.reference_nT;
    }
    return ext;
  }
  const std::vector<Eigen::Index> idx =
      SubsampleIndices(data, opt.level, kClosedFormMaxSamples, sel);
  const Eigen::VectorXd identity_start = ext;
  ClosedFormResult start;
  if (plan.IsFree(plan.layout.Tau())) {
    const int g = opt.time_shift_grid_points;
    std::vector<double>& tau = res->time_shift_profile_s;
    std::vector<double>& rms = res->time_shift_profile_rmse_nT;
    for (int j = 0; j < g; ++j) {
      const double t = opt.time_shift_max_s * (2.0 * j / (g - 1) - 1.0);
      Eigen::VectorXd trial = identity_start;
      ClosedFormResult cf;
      const bool ok = SolveAt(data, opt, plan, idx, t, &trial, &cf);
      tau.push_back(t);
      rms.push_back(ok ? RmsOn(data, plan, idx, trial, unknown_ref)
                       : std::numeric_limits<double>::infinity());
    }
    const double best = ProfileMinimum(tau, rms);
    if (!SolveAt(data, opt, plan, idx, best, &ext, &start)) ext = identity_start;
  } else {
    const double tau_held = plan.held_values[plan.layout.Tau()];
    if (!SolveAt(data, opt, plan, idx, tau_held, &ext, &start)) ext = identity_start;
  }
  AddStartDiagnostic(start, res);
  return ext;
}

}  // namespace magcal::estimation_detail
