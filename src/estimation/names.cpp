// Names, option checks and small helpers of the calibration contract (calibrate.h).
#include <cmath>
#include <sstream>

#include "magcal/core/error.h"
#include "magcal/estimation/calibrate.h"

namespace magcal {

std::string_view ToString(ModelLevel level) {
  switch (level) {
    case ModelLevel::kBias:
      return "bias";
    case ModelLevel::kBiasScale:
      return "bias-scale";
    case ModelLevel::kConstant:
      return "constant";
    case ModelLevel::kFull:
      return "full";
  }
  return "unknown";
}

ModelLevel ParseModelLevel(std::string_view name) {
  for (ModelLevel l : kModelLevels) {
    if (name == ToString(l)) return l;
  }
  throw InputError("unknown model level '" + std::string(name) +
                   "' (expected bias, bias-scale, constant or full)");
}

std::string_view ToString(ReferenceMode mode) {
  switch (mode) {
    case ReferenceMode::kGiven:
      return "given";
    case ReferenceMode::kUnknownConstant:
      return "unknown-constant";
  }
  return "unknown";
}

std::string_view ToString(LossFunction loss) {
  switch (loss) {
    case LossFunction::kSquared:
      return "squared";
    case LossFunction::kHuber:
      return "huber";
    case LossFunction::kCauchy:
      return "cauchy";
  }
  return "unknown";
}

LossFunction ParseLossFunction(std::string_view name) {
  for (LossFunction l : {LossFunction::kSquared, LossFunction::kHuber, LossFunction::kCauchy}) {
    if (name == ToString(l)) return l;
  }
  throw InputError("unknown loss function '" + std::string(name) +
                   "' (expected squared, huber or cauchy)");
}

std::string_view ToString(DiagnosticSeverity severity) {
  switch (severity) {
    case DiagnosticSeverity::kInfo:
      return "info";
    case DiagnosticSeverity::kWarning:
      return "warning";
    case DiagnosticSeverity::kError:
      return "error";
  }
  return "unknown";
}

std::string_view ToString(FitStatus status) {
  switch (status) {
    case FitStatus::kConverged:
      return "converged";
    case FitStatus::kMaxIterations:
      return "max-iterations";
    case FitStatus::kFailed:
      return "failed";
    case FitStatus::kRefused:
      return "refused";
  }
  return "unknown";
}

bool FitOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* reason) {
    if (why) *why = reason;
    return false;
  };
  if (!(loss_scale_nT >= 0 && std::isfinite(loss_scale_nT))) {
    return fail("loss_scale_nT must be finite and >= 0 (0 = automatic)");
  }
  if (!(outlier_threshold_sigma > 0 && std::isfinite(outlier_threshold_sigma))) {
    return fail("outlier_threshold_sigma must be finite and > 0");
  }
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(function_tolerance >= 0 && std::isfinite(function_tolerance))) {
    return fail("function_tolerance must be finite and >= 0");
  }
  if (!(parameter_tolerance >= 0 && std::isfinite(parameter_tolerance))) {
    return fail("parameter_tolerance must be finite and >= 0");
  }
  if (num_threads < 1 || num_threads > 256) return fail("num_threads must be in [1, 256]");
  return true;
}

std::string FitSummary::BriefReport() const {
  std::ostringstream os;
  os << "Levenberg-Marquardt: " << ToString(status) << " after " << iterations
     << " iterations; cost " << initial_cost << " -> " << final_cost << " nT^2; " << time_s * 1e3
     << " ms. " << message;
  return os.str();
}

double FitResult::AngularAccuracyDeg(double rmse_nT, double field_nT) {
  constexpr double kRadToDeg = 57.29577951308232;
  if (!(field_nT > 0)) return std::numeric_limits<double>::quiet_NaN();
  return rmse_nT / field_nT * kRadToDeg;
}

bool FitResult::HasErrors() const {
  for (const Diagnostic& d : diagnostics) {
    if (d.severity == DiagnosticSeverity::kError) return true;
  }
  return false;
}

}  // namespace magcal
