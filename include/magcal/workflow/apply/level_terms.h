#pragma once
// What a consumer of a calibration level (apply, export) must do with the parts beyond the
// sensor model: the time shift τ and the temperature scale k of the model terms, and the
// alignment rotation of a vector calibration. Nothing is silently dropped: each is applied or
// the level is refused, naming the reason.
#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "magcal/estimation/calibrate.h"

namespace magcal::workflow {

/// True if the level carries a temperature scale (some k ≠ 0).
bool HasTemperatureScale(const FitResult& level);

/// Throws InputError if the level has a time shift τ ≠ 0 (`what` cannot shift the channels by
/// τ: a sample's correction would need the channels' neighbouring samples) or, unless
/// `temperature_supported`, a temperature scale, or, unless `drift_supported`, a bias drift.
/// `what` names the consumer ("apply", ...).
void RefuseUnsupportedTerms(const FitResult& level, std::string_view what,
                            bool temperature_supported, bool drift_supported = false);

/// The level's bias drift taken out of `data`'s raw readings, raw − ḃ·(t − t₀)/86400, so that
/// the level's model (bias b₀ of t₀) applies; nothing without a drift. Throws InputError naming
/// the data set if it has no times.
void RemoveBiasDrift(const FitResult& level, Dataset* data);

/// Index of the level's temperature channel among `channel_names` (the S columns' order);
/// throws InputError if it is not there.
int TemperatureChannelIndex(const FitResult& level, const std::vector<std::string>& channel_names);

/// The calibrated field with the temperature scale (nT):
/// B = A·D⁻¹·(raw − bias − S·u), D = I + diag(k)·(θ − θ₀), θ = u[temperature_index] (°C).
Eigen::Vector3d CorrectWithTemperature(const FitResult& level, const Eigen::Matrix3d& a_matrix,
                                       const Eigen::Vector3d& raw_nT,
                                       const Eigen::Ref<const Eigen::VectorXd>& u,
                                       int temperature_index);

}  // namespace magcal::workflow
