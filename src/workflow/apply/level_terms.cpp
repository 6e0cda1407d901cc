// Applying or refusing a level's model terms (see level_terms.h).
#include "magcal/workflow/apply/level_terms.h"

#include "magcal/core/error.h"
#include "magcal/core/format.h"

namespace magcal::workflow {

bool HasTemperatureScale(const FitResult& level) {
  return level.temperature_scale_per_degC.cwiseAbs().maxCoeff() > 0;
}

void RefuseUnsupportedTerms(const FitResult& level, std::string_view what,
                            bool temperature_supported, bool drift_supported) {
  const std::string level_name(ToString(level.level));
  if (level.time_shift_s != 0.0) {
    throw InputError("the " + level_name +
                     " level has a time shift tau = " + FormatSignificant(level.time_shift_s) +
                     " s between the magnetometer and the channels, which " + std::string(what) +
                     " cannot apply (it would need the channels at t - tau): shift the "
                     "telemetry's time stamps by tau, or calibrate without --time-shift");
  }
  if (!temperature_supported && HasTemperatureScale(level)) {
    throw InputError("the " + level_name + " level has a temperature scale (channel " +
                     level.temperature_channel + "), which " + std::string(what) +
                     " cannot represent: calibrate without --temperature-scale for this use");
  }
  if (!drift_supported && level.has_bias_drift) {
    throw InputError("the " + level_name +
                     " level has a bias drifting with time (--drift), which " + std::string(what) +
                     " cannot represent: calibrate without --drift (e.g. on recent data) for "
                     "this use");
  }
}

void RemoveBiasDrift(const FitResult& level, Dataset* data) {
  if (!level.has_bias_drift) return;
  if (data->time_s.size() != data->size()) {
    throw InputError(
        "the calibration's bias drifts with time (--drift): the data need a time "
        "column",
        data->source);
  }
  for (Eigen::Index i = 0; i < data->size(); ++i) {
    data->raw_nT.col(i) -= level.bias_drift_nT_per_day *
                           ((data->time_s[i] - level.bias_drift_reference_time_s) / 86400.0);
  }
}

int TemperatureChannelIndex(const FitResult& level, const std::vector<std::string>& channel_names) {
  for (std::size_t i = 0; i < channel_names.size(); ++i) {
    if (channel_names[i] == level.temperature_channel) return static_cast<int>(i);
  }
  throw InputError("the temperature scale's channel '" + level.temperature_channel +
                   "' is not among the calibration's channels");
}

Eigen::Vector3d CorrectWithTemperature(const FitResult& level, const Eigen::Matrix3d& a_matrix,
                                       const Eigen::Vector3d& raw_nT,
                                       const Eigen::Ref<const Eigen::VectorXd>& u,
                                       int temperature_index) {
  const double dtheta = u[temperature_index] - level.temperature_reference_degC;
  const Eigen::Vector3d d = Eigen::Vector3d::Ones() + level.temperature_scale_per_degC * dtheta;
  const Eigen::Vector3d off = level.model.Offset(u);
  return a_matrix * (raw_nT - off).cwiseQuotient(d);
}

}  // namespace magcal::workflow
