// Attitude-aided vector calibration: scalar start, Wahba rotation, Levenberg–Marquardt on the
// vector residuals, covariance, diagnostics (see vector_calibration.h).
#include "magcal/estimation/vector_calibration.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "diagnostics.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "magcal/core/statistics.h"
#include "magcal/estimation/partial_sums.h"
#include "normal_equations.h"
#include "parameters.h"
#include "vector_attitude_check.h"
#include "vector_residual.h"

namespace magcal {
namespace {

using estimation_detail::MakeDiagnostic;
using estimation_detail::RotationIndex;

/// Covariance σ²·(JᵀJ)⁻¹ over the free entries (pseudo-inverse after scaling to unit diagonal),
/// scattered into an (np + 3)² matrix over [packed model, θ]; returns the condition number.
double VectorCovariance(const PartialSums& ne, const std::vector<int>& free, int k,
                        Eigen::MatrixXd* cov) {
  const int np = NumParameters(k);
  const int p = static_cast<int>(free.size());
  double condition = 0.0;
  const Eigen::MatrixXd cf =
      estimation_detail::FreeCovariance(ne.jtj, ne.sum_weight, ne.sum_weighted_r2, &condition);
  *cov = Eigen::MatrixXd::Zero(np + 3, np + 3);
  auto slot = [&](int j) { return j < np ? j : j - 1; };  // drop the R slot
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < p; ++j) {
      (*cov)(slot(free[static_cast<std::size_t>(i)]), slot(free[static_cast<std::size_t>(j)])) =
          cf(i, j);
    }
  }
  return condition;
}

/// The result's model part: packed covariance, σ, correlation, estimated flags.
void FillModelCovariance(const Eigen::MatrixXd& cov_rot, const std::vector<int>& free, int np,
                         FitResult* res) {
  res->covariance = cov_rot.topLeftCorner(np, np);
  res->sigma = res->covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  res->correlation = Eigen::MatrixXd::Identity(np, np);
  for (int i = 0; i < np; ++i) {
    for (int j = 0; j < np; ++j) {
      if (i != j && res->sigma[i] > 0 && res->sigma[j] > 0) {
        res->correlation(i, j) = res->covariance(i, j) / (res->sigma[i] * res->sigma[j]);
      }
    }
  }
  res->estimated.assign(static_cast<std::size_t>(np), false);
  for (int j : free) {
    if (j < np) res->estimated[static_cast<std::size_t>(j)] = true;
  }
  for (int a = 0; a < 3; ++a) {
    res->alignment.rotation_sigma_rad[a] = std::sqrt(std::max(0.0, cov_rot(np + a, np + a)));
  }
}

/// RMS over samples and axes of R_body_from_sensor·Correct(raw) − B_body (nT).
double BodyRmse(const SensorModel& model, const Eigen::Matrix3d& sensor_from_body,
                const Dataset& data, const Eigen::Matrix3Xd& b_body) {
  double ss = 0.0;
  const int k = data.num_channels();
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    const Eigen::VectorXd u = k > 0 ? Eigen::VectorXd(data.aux.col(i)) : Eigen::VectorXd();
    const Eigen::Vector3d c = model.Correct(data.raw_nT.col(i), u);
    ss += (sensor_from_body.transpose() * c - b_body.col(i)).squaredNorm();
  }
  return std::sqrt(ss / (3.0 * static_cast<double>(std::max<Eigen::Index>(1, data.size()))));
}

/// The scalar-calibrated field (3×N, nT, sensor frame) of every sample.
Eigen::Matrix3Xd ScalarCorrected(const SensorModel& model, const Dataset& data) {
  Eigen::Matrix3Xd c(3, data.size());
  const int k = data.num_channels();
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    const Eigen::VectorXd u = k > 0 ? Eigen::VectorXd(data.aux.col(i)) : Eigen::VectorXd();
    c.col(i) = model.Correct(data.raw_nT.col(i), u);
  }
  return c;
}

/// Residual statistics of the final model: magnitude RMSEs against |B_ref|, the vector RMSE,
/// BIC of the vector residuals, outliers (a component beyond the threshold × robust σ).
void FillStatistics(const Dataset& data, const Eigen::Matrix3Xd& b_body, const FitOptions& opt,
                    int p, FitResult* res) {
  const Eigen::Matrix3d rot = res->alignment.SensorFromBody();
  const Eigen::Matrix3Xd r = VectorResiduals(res->model, rot, data, b_body);
  const double limit =
      opt.outlier_threshold_sigma * RobustSigmaAboutZero({r.data(), r.data() + r.size()});
  res->outliers.clear();
  const Eigen::VectorXd mag = MagnitudeResiduals(res->model, data);
  double ss_in = 0.0;
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (limit > 0 && r.col(i).cwiseAbs().maxCoeff() > limit) {
      res->outliers.push_back(i);
    } else {
      ss_in += mag[i] * mag[i];
    }
  }
  const double n = static_cast<double>(std::max<Eigen::Index>(1, data.size()));
  const double n_in = std::max(1.0, n - static_cast<double>(res->outliers.size()));
  res->rmse_all_nT = std::sqrt(mag.squaredNorm() / n);
  res->rmse_after_nT = std::sqrt(ss_in / n_in);
  res->bic = Bic(r.squaredNorm(), 3 * n, p);
  res->alignment.vector_rmse_nT = BodyRmse(res->model, rot, data, b_body);
}

/// Diagnostics of the refinement and of the fitted problem (conditioning, convergence, outliers).
void DiagnoseRefinement(const LmResult& lm, double condition, const FitOptions& opt,
                        FitResult* res) {
  namespace th = diagnostic_thresholds;
  if (lm.summary.status == FitStatus::kFailed) {
    res->diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kError, "convergence",
                                              "the vector refinement failed: " + lm.summary.message,
                                              0.0, 0.0));
  } else if (lm.summary.status == FitStatus::kMaxIterations) {
    res->diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kWarning, "convergence",
                                              "the vector refinement stopped at max_iterations (" +
                                                  std::to_string(opt.max_iterations) +
                                                  "): raise max_iterations, or check the attitude",
                                              opt.max_iterations, opt.max_iterations));
  }
  if (condition > th::kConditionWarn) {
    const bool error = condition > th::kConditionError;
    res->diagnostics.push_back(MakeDiagnostic(
        error ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning, "conditioning",
        "the vector fit's normal matrix is " +
            std::string(error ? "numerically singular" : "ill conditioned") +
            " (condition number " + FormatSignificant(condition) +
            " after diagonal scaling): the body-frame field directions do not span three "
            "dimensions (a rotation about them is unobservable); use data with more varied "
            "attitudes",
        condition, error ? th::kConditionError : th::kConditionWarn));
  }
  if (!res->outliers.empty()) {
    const double frac =
        static_cast<double>(res->outliers.size()) / static_cast<double>(res->num_samples);
    res->diagnostics.push_back(MakeDiagnostic(
        frac > th::kOutlierFractionWarn ? DiagnosticSeverity::kWarning : DiagnosticSeverity::kInfo,
        "outliers",
        std::to_string(res->outliers.size()) + " samples have a vector residual component beyond " +
            FormatSignificant(opt.outlier_threshold_sigma) + " robust sigma",
        frac, th::kOutlierFractionWarn));
  }
}

/// The scalar fit on `data` with |B_ref| as its reference magnitude.
FitResult ScalarStart(const Dataset& data, const AttitudeReference& att, const FitOptions& opt) {
  Dataset d = data;
  d.ref_nT = att.b_ref_nT.colwise().norm().transpose();
  return Calibrate(d, opt);
}

}  // namespace

Eigen::Matrix3d Alignment::SensorFromBody() const {
  return estimation_detail::RotationFromVector(rotation_rad);
}

void AttitudeReference::Validate(Eigen::Index n, const std::string& source) const {
  if (q_ref_from_body.cols() != n || b_ref_nT.cols() != n) {
    throw InputError("the attitude has " + std::to_string(q_ref_from_body.cols()) +
                         " quaternions and " + std::to_string(b_ref_nT.cols()) +
                         " reference vectors for " + std::to_string(n) + " samples",
                     source);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const double qn = q_ref_from_body.col(i).norm();
    if (!q_ref_from_body.col(i).allFinite() || std::abs(qn - 1.0) > 1e-3) {
      throw InputError("sample " + std::to_string(i + 1) + ": the attitude quaternion has norm " +
                           FormatSignificant(qn) + " (expected a unit quaternion)",
                       source);
    }
    if (!b_ref_nT.col(i).allFinite() || !(b_ref_nT.col(i).norm() > 0)) {
      throw InputError(
          "sample " + std::to_string(i + 1) + ": the reference field vector is zero or not finite",
          source);
    }
  }
}

Eigen::Matrix3Xd ReferenceInBody(const AttitudeReference& att) {
  Eigen::Matrix3Xd b(3, att.size());
  for (Eigen::Index i = 0; i < att.size(); ++i) {
    const Eigen::Vector4d& q = att.q_ref_from_body.col(i);
    const Eigen::Quaterniond qr(q[0], q[1], q[2], q[3]);
    b.col(i) = qr.normalized().conjugate() * Eigen::Vector3d(att.b_ref_nT.col(i));
  }
  return b;
}

bool VectorFitOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!scalar.IsValid(why)) return false;
  if (scalar.reference != ReferenceMode::kGiven) {
    return fail("the vector fit needs the reference field (no unknown-constant reference)");
  }
  if (scalar.loss != LossFunction::kSquared) {
    return fail(
        "the vector fit uses the squared loss (a robust loss of the 3 vector residuals per "
        "sample is not implemented; the scalar start still flags outliers)");
  }
  if (scalar.prior || scalar.hold.Any() || !scalar.fixed.empty() || scalar.estimate_time_shift ||
      scalar.estimate_temperature_scale || scalar.estimate_bias_drift) {
    return fail(
        "the vector fit supports the plain model only: no prior, held or fixed parameters (its "
        "refinement holds nothing but what the level leaves out), time shift, temperature scale "
        "or bias drift (the vector residual has none of these terms yet)");
  }
  if (!(mismatch_ratio > 1) || !(noise_ratio > 1) || noise_ratio > mismatch_ratio) {
    return fail("need 1 < noise_ratio <= mismatch_ratio");
  }
  return true;
}

Eigen::Matrix3Xd VectorResiduals(const SensorModel& model, const Eigen::Matrix3d& sensor_from_body,
                                 const Dataset& data,
                                 const Eigen::Ref<const Eigen::Matrix3Xd>& b_body_nT) {
  const Eigen::Matrix3d m = model.ScaleSkew() * sensor_from_body;
  Eigen::Matrix3Xd r = m * b_body_nT - data.raw_nT;
  r.colwise() += model.bias_nT;
  if (data.num_channels() > 0) r += model.s_nT_per_unit * data.aux;
  return r;
}

Eigen::Vector3d CorrectToBody(const SensorModel& model, const Alignment& alignment,
                              const Eigen::Vector3d& raw_nT,
                              const Eigen::Ref<const Eigen::VectorXd>& u) {
  return alignment.SensorFromBody().transpose() * model.Correct(raw_nT, u);
}

std::vector<VectorFitResult> CompareVectorLevels(const Dataset& data,
                                                 const AttitudeReference& attitude,
                                                 const VectorFitOptions& options) {
  std::vector<VectorFitResult> out;
  for (ModelLevel level : kModelLevels) {
    VectorFitOptions o = options;
    o.scalar.level = level;
    out.push_back(CalibrateVector(data, attitude, o));
    if (level == options.scalar.level) break;
  }
  return out;
}

VectorFitResult CalibrateVector(const Dataset& data, const AttitudeReference& att,
                                const VectorFitOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("vector fit options: " + why);
  data.Validate();
  att.Validate(data.size(), data.source);
  const FitOptions& opt = options.scalar;
  const int k = data.num_channels();
  const int np = NumParameters(k);
  VectorFitResult out;
  out.scalar = ScalarStart(data, att, opt);
  FitResult& res = out.fit;
  res = out.scalar;  // names, level, the start's numbers if the vector fit cannot run
  res.alignment.reference_frame = att.frame;
  res.alignment.attitude_convention = att.convention;
  auto finish = [&](FitStatus status, const std::string& message) {
    res.summary.status = status;
    if (!message.empty()) res.summary.message = message;
    res.summary.time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  if (!out.scalar.summary.IsUsable()) {
    res.diagnostics.push_back(MakeDiagnostic(DiagnosticSeverity::kError, "vector_start",
                                             "the scalar fit that starts the vector fit was " +
                                                 std::string(ToString(out.scalar.summary.status)) +
                                                 " (see its diagnostics)",
                                             0.0, 0.0));
    return finish(FitStatus::kRefused, "the scalar start failed");
  }
  // --- Start: scalar model, Wahba rotation -------------------------------------------------
  const Eigen::Matrix3Xd b_body = ReferenceInBody(att);
  const Eigen::Matrix3Xd corrected = ScalarCorrected(out.scalar.model, data);
  out.start_sensor_from_body =
      estimation_detail::WahbaRotation(corrected, b_body, &out.start_rmse_nT);
  res.alignment.vector_rmse_start_nT =
      BodyRmse(out.scalar.model, Eigen::Matrix3d::Identity(), data, b_body);
  Eigen::VectorXd ext = Eigen::VectorXd::Zero(np + 4);
  ext.head(np) = out.scalar.model.Pack();
  ext.segment<3>(RotationIndex(k)) =
      estimation_detail::VectorFromRotation(out.start_sensor_from_body);
  std::vector<int> free = estimation_detail::LevelParameters(opt.level, k, false);
  for (int a = 0; a < 3; ++a) free.push_back(RotationIndex(k) + a);
  // --- Refinement, covariance --------------------------------------------------------------
  const auto normal = [&](const Eigen::VectorXd& x) {
    return estimation_detail::VectorNormalEquations(x, free, data, b_body);
  };
  const LmResult lm = MinimizeLevenbergMarquardt(normal, ext, free, k, false, opt);
  res.diagnostics.clear();
  for (const Diagnostic& d : out.scalar.diagnostics) {
    if (d.code == "coverage" || d.code == "channel_excitation" || d.code == "collinear_channels") {
      res.diagnostics.push_back(d);
    }
  }
  res.summary = lm.summary;
  res.model = SensorModel::Unpack(lm.x.head(np));
  res.alignment.estimated = true;
  res.alignment.rotation_rad = lm.x.segment<3>(RotationIndex(k));
  const double condition = VectorCovariance(lm.normal, free, k, &out.covariance_with_rotation);
  FillModelCovariance(out.covariance_with_rotation, free, np, &res);
  FillStatistics(data, b_body, opt, static_cast<int>(free.size()), &res);
  DiagnoseRefinement(lm, condition, opt, &res);
  estimation_detail::DiagnoseAttitude(data, att, out.scalar, corrected, lm.normal, options, &res);
  if (lm.summary.status == FitStatus::kFailed) return finish(FitStatus::kFailed, "");
  if (res.HasErrors()) {
    return finish(FitStatus::kRefused,
                  "refused: the vector fit is not consistent with the data (see diagnostics)");
  }
  return finish(lm.summary.status, "");
}

}  // namespace magcal
