#include "magcal/realtime/corrector.h"

#include <utility>

#include "magcal/core/error.h"

namespace magcal {

magcal_corrector_params ToCorrectorParams(const SensorModel& model) {
  std::string why;
  if (!model.IsValid(&why)) throw InputError("cannot build a corrector: " + why);
  if (model.num_channels() > Corrector::kMaxChannels) {
    throw InputError("cannot build a corrector: the model has " +
                     std::to_string(model.num_channels()) + " telemetry channels; at most " +
                     std::to_string(Corrector::kMaxChannels) + " are supported");
  }
  magcal_corrector_params p{};
  p.num_channels = model.num_channels();
  const Eigen::Matrix3d a = model.Correction();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.a[3 * r + c] = a(r, c);
  }
  for (int i = 0; i < 3; ++i) p.bias_nT[i] = model.bias_nT[i];
  for (int k = 0; k < p.num_channels; ++k) {
    for (int i = 0; i < 3; ++i) p.s_nT_per_unit[3 * k + i] = model.s_nT_per_unit(i, k);
  }
  return p;
}

Corrector::Corrector(const SensorModel& model, std::vector<std::string> channel_names)
    : model_(model), channel_names_(std::move(channel_names)), params_(ToCorrectorParams(model)) {
  if (!channel_names_.empty() && static_cast<int>(channel_names_.size()) != model.num_channels()) {
    throw InputError("the calibration has " + std::to_string(model.num_channels()) +
                     " telemetry channels but " + std::to_string(channel_names_.size()) +
                     " channel names were given");
  }
}

void Corrector::Correct(const double* raw_nT, const double* u, double* out_nT) const noexcept {
  magcal_correct(&params_, raw_nT, u, out_nT);
}

Eigen::Vector3d Corrector::Correct(const Eigen::Vector3d& raw_nT,
                                   const Eigen::Ref<const Eigen::VectorXd>& u) const {
  if (u.size() != num_channels()) {
    throw InputError("the calibration has " + std::to_string(num_channels()) +
                     " telemetry channels but " + std::to_string(u.size()) + " values were given");
  }
  Eigen::Vector3d out;
  Correct(raw_nT.data(), u.size() > 0 ? u.data() : nullptr, out.data());
  return out;
}

int Corrector::ChannelIndex(std::string_view name) const {
  for (std::size_t i = 0; i < channel_names_.size(); ++i) {
    if (channel_names_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::Matrix3d Corrector::correction_matrix() const {
  Eigen::Matrix3d a;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) a(r, c) = params_.a[3 * r + c];
  }
  return a;
}

}  // namespace magcal
