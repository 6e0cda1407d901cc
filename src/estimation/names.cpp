// Names, option checks and small helpers of the calibration contract (calibrate.h).
#include <algorithm>
#include <cmath>
#include <exception>
#include <sstream>
#include <string>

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

ModelLevel DefaultLevel(int num_channels) {
  return num_channels > 0 ? ModelLevel::kFull : ModelLevel::kConstant;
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
  std::string reason;
  if (prior && !prior->IsValid(&reason)) {
    if (why) *why = "prior: " + reason;
    return false;
  }
  for (const FixedParameter& f : fixed) {
    if (f.name.empty()) return fail("a fixed parameter has no name");
    if (f.value && !std::isfinite(*f.value)) return fail("a fixed parameter's value is not finite");
    // Values a sensor model cannot hold (SensorModel::IsValid): refused here, where they are
    // given, not by the reader of the calibration file written with them.
    const bool scale = f.name == "a" || f.name == "b" || f.name == "c";
    const bool angle = f.name == "rho_rad" || f.name == "phi_rad" || f.name == "lambda_rad";
    if (f.value && scale && !(*f.value > 0)) {
      if (why)
        *why =
            "fixed " + f.name + " = " + std::to_string(*f.value) + ": a scale factor must be > 0";
      return false;
    }
    if (f.value && angle && !(std::abs(*f.value) < 1.5707963267948966)) {
      if (why)
        *why = "fixed " + f.name + " = " + std::to_string(*f.value) +
               ": a non-orthogonality angle must lie within +/-pi/2 rad";
      return false;
    }
  }
  if (!(time_shift_max_s > 0 && std::isfinite(time_shift_max_s))) {
    return fail("time_shift_max_s must be finite and > 0");
  }
  if (time_shift_grid_points < 3 || time_shift_grid_points > 10001 ||
      time_shift_grid_points % 2 == 0) {
    return fail("time_shift_grid_points must be odd and in [3, 10001]");
  }
  if (estimate_temperature_scale && temperature_channel.empty()) {
    return fail("estimate_temperature_scale needs temperature_channel");
  }
  if (std::isinf(temperature_reference_degC)) {
    return fail("temperature_reference_degC must be finite (or NaN for the mean)");
  }
  if (std::isinf(bias_drift_reference_time_s)) {
    return fail("bias_drift_reference_time_s must be finite (or NaN for the mean time)");
  }
  return true;
}

ParameterGroups ParseParameterGroups(std::string_view list) {
  ParameterGroups g;
  std::size_t pos = 0;
  while (pos <= list.size() && !list.empty()) {
    const std::size_t comma = list.find(',', pos);
    const std::string_view item =
        list.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    if (item == "scale") {
      g.scale = true;
    } else if (item == "angles") {
      g.angles = true;
    } else if (item == "shape") {
      g.scale = g.angles = true;
    } else if (item == "bias") {
      g.bias = true;
    } else if (item == "channels" || item == "s") {
      g.channels = true;
    } else {
      throw InputError("unknown parameter group '" + std::string(item) +
                       "' (expected scale, angles, shape, bias or channels)");
    }
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  return g;
}

std::string ToString(const ParameterGroups& groups) {
  std::string out;
  auto add = [&out](bool on, const char* name) {
    if (on) out += (out.empty() ? "" : ",") + std::string(name);
  };
  add(groups.scale, "scale");
  add(groups.angles, "angles");
  add(groups.bias, "bias");
  add(groups.channels, "channels");
  return out;
}

FixedParameter ParseFixedParameter(std::string_view text) {
  FixedParameter f;
  const std::size_t eq = text.find('=');
  f.name = std::string(text.substr(0, eq));
  if (f.name.empty()) throw InputError("a fixed parameter needs a name (NAME or NAME=VALUE)");
  if (eq != std::string_view::npos) {
    const std::string value(text.substr(eq + 1));
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != value.size() || !std::isfinite(v)) {
      throw InputError("fixed parameter '" + f.name + "': '" + value + "' is not a finite number");
    }
    f.value = v;
  }
  return f;
}

SensorModel AlignPriorChannels(const SensorModel& prior,
                               const std::vector<std::string>& prior_channels,
                               const std::vector<std::string>& data_channels,
                               std::vector<std::string>* dropped) {
  if (static_cast<int>(prior_channels.size()) != prior.num_channels()) {
    throw InputError("the prior calibration has " + std::to_string(prior.num_channels()) +
                     " S columns but " + std::to_string(prior_channels.size()) + " channel names");
  }
  SensorModel out = prior;
  out.s_nT_per_unit = Eigen::Matrix3Xd::Zero(3, static_cast<Eigen::Index>(data_channels.size()));
  for (std::size_t c = 0; c < data_channels.size(); ++c) {
    for (std::size_t p = 0; p < prior_channels.size(); ++p) {
      if (prior_channels[p] == data_channels[c]) {
        out.s_nT_per_unit.col(static_cast<Eigen::Index>(c)) =
            prior.s_nT_per_unit.col(static_cast<Eigen::Index>(p));
      }
    }
  }
  if (dropped) {
    dropped->clear();
    for (const std::string& name : prior_channels) {
      if (std::find(data_channels.begin(), data_channels.end(), name) == data_channels.end()) {
        dropped->push_back(name);
      }
    }
  }
  return out;
}

std::string FitSummary::BriefReport() const {
  std::ostringstream os;
  os << "Levenberg-Marquardt: " << ToString(status) << " after " << iterations
     << " iterations; cost " << initial_cost << " -> " << final_cost << " nT^2; " << time_s * 1e3
     << " ms. " << message;
  return os.str();
}

bool FitResult::HasErrors() const {
  for (const Diagnostic& d : diagnostics) {
    if (d.severity == DiagnosticSeverity::kError) return true;
  }
  return false;
}

}  // namespace magcal
