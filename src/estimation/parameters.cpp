#include "parameters.h"

#include <algorithm>
#include <cmath>

#include "magcal/core/error.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {
namespace {

bool EstimatesScale(ModelLevel level) { return level != ModelLevel::kBias; }

bool InHeldGroup(const ParameterGroups& g, int j) {
  if (j <= param::kC) return g.scale;
  if (j <= param::kLambda) return g.angles;
  if (j <= param::kBiasZ) return g.bias;
  return g.channels;
}

/// Mean of channel c over the selection.
double SelectionMean(const DatasetView& data, int c, const SampleSelection& sel) {
  double sum = 0.0;
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (!sel.Uses(i)) continue;
    sum += data.aux(c, i);
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

/// The term set-up from the options (validating what the terms need from the data).
TermSetup MakeTerms(const DatasetView& data, const FitOptions& opt, const SampleSelection& sel) {
  TermSetup terms;
  if (opt.estimate_time_shift) {
    if (!TimesUsableForShift(data)) {
      throw InputError(
          "the time-shift term needs strictly increasing, finite time stamps for every sample",
          std::string(data.source));
    }
    if (data.num_channels() == 0 || opt.level != ModelLevel::kFull) {
      throw InputError(
          "the time-shift term shifts the telemetry channels: it needs channels and the 'full' "
          "model level",
          std::string(data.source));
    }
    terms.shift = true;
    terms.time_shift_max_s = opt.time_shift_max_s;
  }
  if (opt.estimate_temperature_scale) {
    const int c = ChannelIndex(data, opt.temperature_channel);
    if (c < 0) {
      throw InputError("the temperature channel '" + opt.temperature_channel +
                           "' is not among the data's channels",
                       std::string(data.source));
    }
    if (!EstimatesScale(opt.level)) {
      throw InputError("the temperature-scale term needs a level that estimates scale factors",
                       std::string(data.source));
    }
    terms.temperature_channel = c;
    terms.temperature_reference_degC = std::isnan(opt.temperature_reference_degC)
                                           ? SelectionMean(data, c, sel)
                                           : opt.temperature_reference_degC;
    for (Eigen::Index i = 0; i < data.size(); ++i) {
      terms.temperature_max_abs_delta_degC =
          std::max(terms.temperature_max_abs_delta_degC,
                   std::abs(data.aux(c, i) - terms.temperature_reference_degC));
    }
  }
  return terms;
}

}  // namespace

std::vector<int> LevelParameters(ModelLevel level, int k, bool unknown_reference) {
  std::vector<int> free;
  if (EstimatesScale(level)) {
    // Unknown R: the overall scale is not observable; the convention a = 1 fixes it.
    if (!unknown_reference) free.push_back(param::kA);
    free.push_back(param::kB);
    free.push_back(param::kC);
  }
  if (level == ModelLevel::kConstant || level == ModelLevel::kFull) {
    free.push_back(param::kRho);
    free.push_back(param::kPhi);
    free.push_back(param::kLambda);
  }
  free.push_back(param::kBiasX);
  free.push_back(param::kBiasY);
  free.push_back(param::kBiasZ);
  if (level == ModelLevel::kFull) {
    for (int j = param::kFirstS; j < NumParameters(k); ++j) free.push_back(j);
  }
  if (unknown_reference) free.push_back(NumParameters(k));
  return free;
}

bool ParameterPlan::IsFree(int j) const { return std::binary_search(free.begin(), free.end(), j); }

int ChannelIndex(const DatasetView& data, const std::string& name) {
  for (int c = 0; c < data.num_channels(); ++c) {
    if (data.aux_names[static_cast<std::size_t>(c)] == name) return c;
  }
  return -1;
}

std::vector<std::string> ExtendedNames(const std::vector<std::string>& channel_names) {
  std::vector<std::string> names = SensorModel::ParameterNames(channel_names);
  for (const char* n : {"reference_nT", "tau_s", "k_x_per_degC", "k_y_per_degC", "k_z_per_degC"})
    names.emplace_back(n);
  return names;
}

ParameterPlan MakePlan(const DatasetView& data, const FitOptions& opt, const SampleSelection& sel) {
  const int k = data.num_channels();
  ParameterPlan plan;
  plan.layout.np = NumParameters(k);
  const int np = plan.layout.np;
  const bool unknown_ref = opt.reference == ReferenceMode::kUnknownConstant;
  plan.ext_names = ExtendedNames(data.aux_names);
  plan.terms = MakeTerms(data, opt, sel);

  // Values of the held parameters: nominal, then the prior, then explicit fixed values.
  plan.held_values = Eigen::VectorXd::Zero(plan.layout.size());
  SensorModel held = SensorModel::Identity(k);
  if (opt.prior) {
    const int kp = opt.prior->num_channels();
    if (kp != 0 && kp != k) {
      throw InputError("the prior calibration has " + std::to_string(kp) +
                           " channels but the data have " + std::to_string(k) +
                           ": align them by name first (AlignPriorChannels)",
                       std::string(data.source));
    }
    held = *opt.prior;
    if (kp == 0) held.s_nT_per_unit = Eigen::Matrix3Xd::Zero(3, k);
  }
  plan.held_values.head(np) = held.Pack();

  std::vector<int> free = LevelParameters(opt.level, k, unknown_ref);
  if (plan.terms.time_shift()) free.push_back(plan.layout.Tau());
  if (plan.terms.temperature()) {
    for (int a = 0; a < 3; ++a) free.push_back(plan.layout.K(a));
  }
  std::vector<bool> keep(static_cast<std::size_t>(plan.layout.size()), false);
  for (int j : free) keep[static_cast<std::size_t>(j)] = true;
  for (int j = 0; j < np; ++j) {
    if (InHeldGroup(opt.hold, j)) keep[static_cast<std::size_t>(j)] = false;
  }
  for (const FixedParameter& f : opt.fixed) {
    const auto it = std::find(plan.ext_names.begin(), plan.ext_names.end(), f.name);
    if (it == plan.ext_names.end() || *it == "reference_nT") {
      std::string list;
      for (const std::string& n : plan.ext_names) {
        if (n != "reference_nT") list += (list.empty() ? "" : ", ") + n;
      }
      throw InputError("cannot fix '" + f.name + "': not a parameter of this model (" + list + ")",
                       std::string(data.source));
    }
    const int j = static_cast<int>(it - plan.ext_names.begin());
    keep[static_cast<std::size_t>(j)] = false;
    if (f.value) plan.held_values[j] = *f.value;
  }
  for (int j = 0; j < plan.layout.size(); ++j) {
    if (keep[static_cast<std::size_t>(j)]) plan.free.push_back(j);
  }
  if (plan.free.empty()) {
    throw InputError("nothing to fit: at level " + std::string(ToString(opt.level)) +
                         " every parameter is held or fixed; free at least one group, or "
                         "evaluate the calibration on these data with `magcal validate CAL.json "
                         "DATA.csv`",
                     std::string(data.source));
  }
  return plan;
}

void ApplyHeld(const ParameterPlan& plan, Eigen::VectorXd* ext) {
  for (int j = 0; j < plan.layout.size(); ++j) {
    if (j == plan.layout.R()) continue;  // R is free or unused
    if (!plan.IsFree(j)) (*ext)[j] = plan.held_values[j];
  }
}

}  // namespace magcal::estimation_detail
