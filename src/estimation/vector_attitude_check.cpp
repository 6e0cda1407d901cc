// Is the attitude consistent with the magnetometer? (see vector_attitude_check.h)
#include "vector_attitude_check.h"

#include <cmath>

#include "diagnostics.h"
#include "magcal/core/attitude.h"
#include "magcal/core/error.h"
#include "magcal/core/format.h"
#include "vector_residual.h"

namespace magcal::estimation_detail {
namespace {

std::string Fmt4(double v) { return FormatSignificant(v, 4); }

/// The attitude re-read under `other` (the same file numbers, another convention).
AttitudeReference Reread(const AttitudeReference& att, const AttitudeConvention& as_read,
                         const AttitudeConvention& other) {
  AttitudeReference alt = att;
  for (Eigen::Index i = 0; i < att.size(); ++i) {
    const Eigen::Vector4d& c = att.q_ref_from_body.col(i);
    const Eigen::Vector4d cols =
        AttitudeColumns(Eigen::Quaterniond(c[0], c[1], c[2], c[3]), as_read);
    const Eigen::Quaterniond q = ReferenceFromBody(cols, other);
    alt.q_ref_from_body.col(i) << q.w(), q.x(), q.y(), q.z();
  }
  return alt;
}

/// " Read as CONVENTION the quaternions fit far better (...)" or "" if no other reading does.
std::string BetterConvention(const AttitudeReference& att, const Eigen::Matrix3Xd& corrected) {
  AttitudeConvention as_read;
  try {
    as_read = ParseAttitudeConvention(att.convention);
  } catch (const InputError&) {
    return "";
  }
  using C = AttitudeConvention;
  double rms_now = 0.0;
  WahbaRotation(corrected, ReferenceInBody(att), &rms_now);
  double best = rms_now;
  std::string best_name;
  for (int flip = 1; flip < 4; ++flip) {
    C other = as_read;
    if (flip & 1) {
      other.order =
          as_read.order == C::Order::kScalarFirst ? C::Order::kScalarLast : C::Order::kScalarFirst;
    }
    if (flip & 2) {
      other.direction = as_read.direction == C::Direction::kBodyToReference
                            ? C::Direction::kReferenceToBody
                            : C::Direction::kBodyToReference;
    }
    double rms = 0.0;
    WahbaRotation(corrected, ReferenceInBody(Reread(att, as_read, other)), &rms);
    if (rms < best) {
      best = rms;
      best_name = ToString(other);
    }
  }
  if (best_name.empty() || !(best < 0.5 * rms_now)) return "";
  return " Read as '" + best_name + "' the quaternions fit far better (best-rotation RMS " +
         Fmt4(best) + " nT against " + Fmt4(rms_now) + " nT as read, '" + ToString(as_read) +
         "'): check --attitude-convention.";
}

}  // namespace

void DiagnoseAttitude(const Dataset& data, const AttitudeReference& att, const FitResult& scalar,
                      const Eigen::Matrix3Xd& corrected, const PartialSums& normal,
                      const VectorFitOptions& options, FitResult* res) {
  (void)data;
  const double vector_rms = std::sqrt(normal.sum_weighted_r2 / std::max(1.0, normal.sum_weight));
  const double scalar_rms = std::max(scalar.rmse_after_nT, 1e-9);
  const double ratio = vector_rms / scalar_rms;
  if (ratio > options.mismatch_ratio) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kError, "attitude_mismatch",
        "the vector residual (" + Fmt4(vector_rms) + " nT per axis) is " + Fmt4(ratio) +
            " times the magnitude residual (" + Fmt4(scalar_rms) +
            " nT): the attitude does not match the magnetometer. Check the quaternion "
            "convention (order, direction), that the reference field is in the attitude's "
            "reference frame (" +
            att.frame + "), and the attitude's time stamps." + BetterConvention(att, corrected),
        ratio, options.mismatch_ratio));
  } else if (ratio > options.noise_ratio) {
    res->diagnostics.push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "attitude_noise",
        "the vector residual (" + Fmt4(vector_rms) + " nT per axis) is " + Fmt4(ratio) +
            " times the magnitude residual (" + Fmt4(scalar_rms) +
            " nT): attitude errors or an attitude time offset; the misalignment's 1-sigma "
            "includes them",
        ratio, options.noise_ratio));
  }
}

}  // namespace magcal::estimation_detail
