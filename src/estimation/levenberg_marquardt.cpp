#include "levenberg_marquardt.h"

#include "magcal/core/angles.h"

namespace magcal::estimation_detail {

LmOptions LmOptions::Of(const FitOptions& fit) {
  LmOptions o;
  o.max_iterations = fit.max_iterations;
  o.function_tolerance = fit.function_tolerance;
  o.parameter_tolerance = fit.parameter_tolerance;
  o.progress = fit.progress;
  o.phase = "fitting, level " + std::string(ToString(fit.level));
  return o;
}

bool LmOptions::IsValid(std::string* why) const {
  auto fail = [&](const char* reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(function_tolerance >= 0 && std::isfinite(function_tolerance))) {
    return fail("function_tolerance must be finite and >= 0");
  }
  if (!(parameter_tolerance >= 0 && std::isfinite(parameter_tolerance))) {
    return fail("parameter_tolerance must be finite and >= 0");
  }
  if (!(initial_damping > 0 && std::isfinite(initial_damping))) {
    return fail("initial_damping must be finite and > 0");
  }
  if (!(stall_damping > initial_damping && singular_damping > initial_damping)) {
    return fail("stall_damping and singular_damping must exceed initial_damping");
  }
  return true;
}

bool ModelAdmissible(const Eigen::VectorXd& ext, int num_channels, bool unknown_reference) {
  const int np = NumParameters(num_channels);
  const SensorModel m = SensorModel::Unpack(ext.head(np));
  if (!(m.a > 0 && m.b > 0 && m.c > 0)) return false;
  if (!(std::abs(m.rho) < kHalfPi && std::abs(m.phi) < kHalfPi && std::abs(m.lambda) < kHalfPi))
    return false;
  return !unknown_reference || ext[np] > 0;
}

}  // namespace magcal::estimation_detail
