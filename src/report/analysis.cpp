#include "magcal/report/analysis.h"

#include <cmath>
#include <set>

#include "magcal/core/error.h"
#include "magcal/core/time.h"

namespace magcal::report {
namespace {

double Rms(const Eigen::VectorXd& v) {
  return v.size() ? std::sqrt(v.squaredNorm() / static_cast<double>(v.size())) : 0.0;
}

std::string SetName(const Dataset& d, std::size_t i) {
  return d.source.empty() ? "set " + std::to_string(i + 1) : d.source;
}

}  // namespace

Dataset ForLevel(const Dataset& data, const FitResult& level) {
  Dataset d = data;
  if (level.has_bias_drift) {
    if (data.time_s.size() != data.size()) {
      throw InputError(
          "the calibration's bias drifts with time (--drift): the data set needs a "
          "time column",
          data.source);
    }
    for (Eigen::Index i = 0; i < d.size(); ++i) {
      d.raw_nT.col(i) -= level.bias_drift_nT_per_day *
                         ((data.time_s[i] - level.bias_drift_reference_time_s) / kSecondsPerDay);
    }
  }
  const int k = level.model.num_channels();
  std::vector<std::string> names = level.channel_names;
  if (static_cast<int>(names.size()) != k) {
    throw InputError("the calibration's " + std::string(ToString(level.level)) + " level has " +
                     std::to_string(k) + " S columns but " + std::to_string(names.size()) +
                     " channel names");
  }
  d.aux = ChannelsInOrder(data, names);
  d.aux_names = names;
  return d;
}

bool ReportInput::IsValid(std::string* why) const {
  auto fail = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (levels.empty()) return fail("the calibration has no fitted level");
  if (selected < 0 || selected >= static_cast<int>(levels.size())) {
    return fail("the selected level " + std::to_string(selected) + " is not one of the " +
                std::to_string(levels.size()) + " levels");
  }
  std::set<ModelLevel> seen;
  for (const FitResult& f : levels) {
    if (!seen.insert(f.level).second) {
      return fail("the level " + std::string(ToString(f.level)) + " appears twice");
    }
    std::string model_why;
    if (!f.model.IsValid(&model_why)) {
      return fail("the " + std::string(ToString(f.level)) +
                  " level's model is not valid: " + model_why);
    }
  }
  if (datasets.empty()) return fail("no data set to report on");
  if (!(stated_noise_floor_nT >= 0.0) || !std::isfinite(stated_noise_floor_nT)) {
    return fail("the stated noise floor must be finite and >= 0 nT");
  }
  return true;
}

Eigen::MatrixXd ChannelsInOrder(const Dataset& data,
                                const std::vector<std::string>& channel_names) {
  Eigen::MatrixXd u(static_cast<Eigen::Index>(channel_names.size()), data.size());
  for (std::size_t k = 0; k < channel_names.size(); ++k) {
    Eigen::Index row = -1;
    for (std::size_t j = 0; j < data.aux_names.size(); ++j) {
      if (data.aux_names[j] == channel_names[k]) row = static_cast<Eigen::Index>(j);
    }
    if (row < 0 || row >= data.aux.rows()) {
      throw InputError("the calibration needs telemetry channel '" + channel_names[k] +
                           "', which this data set does not have",
                       data.source, 0, channel_names[k]);
    }
    u.row(static_cast<Eigen::Index>(k)) = data.aux.row(row);
  }
  return u;
}

ReportAnalysis Analyze(const ReportInput& input) {
  std::string why;
  if (!input.IsValid(&why)) throw InputError("cannot make a report: " + why);
  const FitResult& chosen = input.levels[static_cast<std::size_t>(input.selected)];

  ReportAnalysis out;
  for (std::size_t i = 0; i < input.levels.size(); ++i) {
    const ModelLevel l = input.levels[i].level;
    if (l == ModelLevel::kFull) out.full_level = static_cast<int>(i);
  }
  for (ModelLevel want : {ModelLevel::kConstant, ModelLevel::kBiasScale, ModelLevel::kBias}) {
    for (std::size_t i = 0; i < input.levels.size() && out.constant_level < 0; ++i) {
      if (input.levels[i].level == want) out.constant_level = static_cast<int>(i);
    }
  }

  for (std::size_t s = 0; s < input.datasets.size(); ++s) {
    const Dataset& data = input.datasets[s];
    data.Validate();
    if (data.size() == 0) throw InputError("the data set has no samples", data.source);
    DatasetEvaluation ev;
    ev.name = SetName(data, s);
    ev.is_fit_set = !input.fitted_source.empty() && data.source == input.fitted_source;
    ev.num_samples = data.size();
    ev.has_time = data.time_s.size() == data.size();
    ev.start_s = ev.has_time && data.size() > 0 ? data.time_s(0) : 0.0;
    ev.elapsed_s = ev.has_time ? Eigen::VectorXd(data.time_s.array() - data.time_s(0))
                               : Eigen::VectorXd::LinSpaced(data.size(), 0.0,
                                                            static_cast<double>(data.size() - 1));
    ev.raw_magnitude_nT = data.raw_nT.colwise().norm().transpose();

    // The reference: the data's own; without one, each level is judged by the spread of its
    // calibrated |B| about its mean (as workflow::MagnitudeRmse does, so `validate` agrees).
    for (const FitResult& level : input.levels) {
      const Dataset d = ForLevel(data, level);
      Eigen::VectorXd r;
      if (data.has_reference()) {
        r = MagnitudeResiduals(level.model, d);
      } else {
        r = MagnitudeResiduals(level.model, d, 1.0).array() + 1.0;  // |B_cal|
        r.array() -= r.mean();
      }
      ev.rmse_nT.push_back(Rms(r));
      ev.residual_nT.push_back(std::move(r));
    }
    if (data.has_reference()) {
      ev.ref_nT = data.ref_nT;
    } else {
      // Shown as the reference in figure 1: the chosen level's mean calibrated magnitude.
      const Eigen::VectorXd magnitude =
          MagnitudeResiduals(chosen.model, ForLevel(data, chosen), 1.0).array() + 1.0;
      ev.ref_nT = Eigen::VectorXd::Constant(data.size(), magnitude.mean());
    }
    ev.rmse_raw_nT = data.has_reference()
                         ? Rms(ev.raw_magnitude_nT - ev.ref_nT)
                         : Rms(ev.raw_magnitude_nT.array() - ev.raw_magnitude_nT.mean());

    if (s == 0) {
      const Dataset d = ForLevel(data, chosen);
      out.calibrated_nT.resize(3, data.size());
      for (Eigen::Index k = 0; k < data.size(); ++k) {
        out.calibrated_nT.col(k) = chosen.model.Correct(data.raw_nT.col(k), d.aux.col(k));
      }
      out.coverage.Add(out.calibrated_nT);

      // S·u(t): the chosen level's, or the first level that estimates S.
      auto has_s = [](const FitResult& f) {
        return f.model.num_channels() > 0 && f.model.s_nT_per_unit.cwiseAbs().maxCoeff() > 0.0;
      };
      if (has_s(chosen)) {
        out.current_bias_level = input.selected;
      } else {
        for (std::size_t i = 0; i < input.levels.size() && out.current_bias_level < 0; ++i) {
          if (has_s(input.levels[i])) out.current_bias_level = static_cast<int>(i);
        }
      }
      if (out.current_bias_level >= 0) {
        const FitResult& f = input.levels[static_cast<std::size_t>(out.current_bias_level)];
        out.current_bias_nT = f.model.s_nT_per_unit * ForLevel(data, f).aux;
      } else {
        out.current_bias_nT.resize(3, 0);
      }
    }
    out.sets.push_back(std::move(ev));
  }
  return out;
}

}  // namespace magcal::report
