#pragma once
// Streaming correction: a calibration in, one corrected sample out, no heap allocation per sample.
// The arithmetic is the C API's (magcal/c/magcal_corrector.h), so flight code in C,
// this class and the header `magcal export --format c-header` writes give the same bits.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/c/magcal_corrector.h"
#include "magcal/core/sensor_model.h"

namespace magcal {

/// Applies a SensorModel to samples: field_nT = A·(raw_nT − bias_nT − S·u), A = T⁻¹ precomputed.
/// Immutable after construction; Correct() is const, allocation-free and thread-safe.
class Corrector {
 public:
  /// Largest number of telemetry channels (the C API's fixed-size struct).
  static constexpr int kMaxChannels = MAGCAL_C_MAX_CHANNELS;

  /// @param model          the calibration; must be valid (SensorModel::IsValid).
  /// @param channel_names  the K channel names in the order of the model's S columns; empty
  ///                       means unnamed. Throws InputError if the model is invalid, has more than
  ///                       kMaxChannels channels, or the names do not number K.
  explicit Corrector(const SensorModel& model, std::vector<std::string> channel_names = {});

  /// Corrects one sample. raw_nT: 3 values (nT, sensor frame); u: num_channels() values in the
  /// model's channel order (may be null when K = 0); out_nT: 3 values (nT); may alias raw_nT.
  /// Compiled out of line with -ffp-contract=off, so the bits do not depend on the caller's flags.
  void Correct(const double* raw_nT, const double* u, double* out_nT) const noexcept;

  /// Eigen convenience form; throws InputError if u does not hold num_channels() values.
  Eigen::Vector3d Correct(const Eigen::Vector3d& raw_nT,
                          const Eigen::Ref<const Eigen::VectorXd>& u) const;

  int num_channels() const { return params_.num_channels; }
  const std::vector<std::string>& channel_names() const { return channel_names_; }
  /// Index of the named channel in the model's order, or -1 if there is no such channel.
  int ChannelIndex(std::string_view name) const;

  /// The precomputed correction matrix A = T⁻¹ (dimensionless).
  Eigen::Matrix3d correction_matrix() const;
  /// The parameters as the C API's plain struct (what flight code in C is given).
  const magcal_corrector_params& c_params() const { return params_; }
  /// The model this corrector applies.
  const SensorModel& model() const { return model_; }

 private:
  SensorModel model_;
  std::vector<std::string> channel_names_;
  magcal_corrector_params params_{};
};

/// Fills the C API's struct from a model (A = T⁻¹, row-major). Throws InputError as Corrector.
magcal_corrector_params ToCorrectorParams(const SensorModel& model);

}  // namespace magcal
