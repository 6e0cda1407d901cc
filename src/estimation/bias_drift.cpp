#include "bias_drift.h"

#include <algorithm>
#include <cmath>

#include "magcal/core/error.h"
#include "magcal/core/time.h"

namespace magcal::estimation_detail {
namespace {

/// `m` without its last `cut` rows and columns.
Eigen::MatrixXd Shrink(const Eigen::MatrixXd& m, Eigen::Index cut) {
  if (m.rows() < cut || m.cols() < cut) return m;
  return m.topLeftCorner(m.rows() - cut, m.cols() - cut);
}

}  // namespace

DriftProblem::DriftProblem(const DatasetView& data, const FitOptions& options) {
  const Eigen::Index n = data.size();
  const std::string source(data.source);
  if (data.time_s.size() != n || n == 0) {
    throw InputError(
        "the bias drift needs the time of every sample (a time column, e.g. --time-column)",
        source);
  }
  if (!data.time_s.allFinite()) {
    throw InputError("the bias drift needs finite sample times", source);
  }
  if (std::find(data.aux_names.begin(), data.aux_names.end(), kDriftChannelName) !=
      data.aux_names.end()) {
    throw InputError(std::string("the data already have a channel named ") + kDriftChannelName +
                         ", the name the bias drift uses",
                     source);
  }
  if (options.estimate_time_shift && options.level != ModelLevel::kFull) {
    throw InputError("the time-shift term needs the S terms (level full)", source);
  }
  t0_s_ = std::isnan(options.bias_drift_reference_time_s) ? data.time_s.mean()
                                                          : options.bias_drift_reference_time_s;
  const int k = data.num_channels();
  augmented_ = data.ToDataset();
  augmented_.aux.conservativeResize(k + 1, n);
  augmented_.aux.row(k) = (data.time_s.array() - t0_s_).matrix().transpose() / kSecondsPerDay;
  augmented_.aux_names.push_back(kDriftChannelName);
}

FitOptions DriftProblem::Transform(const FitOptions& options) const {
  FitOptions o = options;
  o.estimate_bias_drift = false;
  o.level = ModelLevel::kFull;
  const int k = augmented_.num_channels() - 1;
  if (o.prior && o.prior->num_channels() == k) {
    SensorModel p = *o.prior;
    p.s_nT_per_unit.conservativeResize(3, k + 1);
    p.s_nT_per_unit.col(k).setZero();
    o.prior = p;
  }
  // What the level leaves at the prior's (or nominal) values stays there.
  if (options.level == ModelLevel::kBias) o.hold.scale = o.hold.angles = true;
  if (options.level == ModelLevel::kBiasScale) o.hold.angles = true;
  // The real channels' S: held below full or when the channels group is held; the drift's is
  // always free.
  if (options.level != ModelLevel::kFull || options.hold.channels) {
    o.hold.channels = false;
    for (int c = 0; c < k; ++c) {
      for (const char* axis : {"x", "y", "z"}) {
        const std::string name =
            std::string("s_") + axis + "_" + augmented_.aux_names[static_cast<std::size_t>(c)];
        const bool already = std::any_of(o.fixed.begin(), o.fixed.end(),
                                         [&](const FixedParameter& f) { return f.name == name; });
        if (!already) o.fixed.push_back(FixedParameter{name, std::nullopt});
      }
    }
  }
  return o;
}

FitResult DriftProblem::Strip(FitResult fit, const FitOptions& options) const {
  const int k = augmented_.num_channels() - 1;
  const int np = NumParameters(k);  // without the drift column
  fit.level = options.level;
  if (fit.model.num_channels() == k + 1) {
    fit.bias_drift_nT_per_day = fit.model.s_nT_per_unit.col(k);
    fit.model.s_nT_per_unit.conservativeResize(3, k);
  }
  if (fit.sigma.size() == np + 3) {
    fit.bias_drift_sigma_nT_per_day = fit.sigma.tail(3);
    fit.sigma.conservativeResize(np);
  }
  fit.covariance = Shrink(fit.covariance, 3);
  fit.correlation = Shrink(fit.correlation, 3);
  if (fit.channel_names.size() == static_cast<std::size_t>(k + 1)) fit.channel_names.pop_back();
  if (fit.parameter_names.size() == static_cast<std::size_t>(np + 3)) {
    fit.parameter_names.resize(static_cast<std::size_t>(np));
  }
  if (fit.estimated.size() == static_cast<std::size_t>(np + 3)) {
    fit.estimated.resize(static_cast<std::size_t>(np));
  }
  fit.has_bias_drift = true;
  fit.bias_drift_reference_time_s = t0_s_;
  return fit;
}

}  // namespace magcal::estimation_detail
