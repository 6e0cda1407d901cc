#include "magcal/workflow/calibrate/staged_fit.h"

#include <algorithm>

#include "magcal/core/error.h"
#include "magcal/io/sha256.h"
#include "magcal/io/units.h"
#include "magcal/workflow/file/calibration_json.h"

namespace magcal::workflow {
namespace {

bool IsGroupName(const std::string& item) {
  for (const char* g : {"scale", "angles", "shape", "bias", "channels", "s"}) {
    if (item == g) return true;
  }
  return false;
}

std::vector<std::string> SplitComma(const std::string& text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    std::string item = text.substr(pos, comma - pos);
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
    pos = comma + 1;
  }
  return out;
}

/// Index of the data channel the prior channel `name` maps to, or −1: the same name, else the
/// one data channel with the same base name (SplitColumnUnit).
int MatchChannel(const std::string& name, const std::vector<std::string>& channels) {
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (channels[c] == name) return static_cast<int>(c);
  }
  const std::string base = io::SplitColumnUnit(name).base;
  int found = -1;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (io::SplitColumnUnit(channels[c]).base != base) continue;
    if (found >= 0) return -1;  // ambiguous: no match by base name
    found = static_cast<int>(c);
  }
  return found;
}

/// Factor converting S per prior unit into S per data unit (1 when either unit is unknown, with
/// a warning). Throws InputError when they measure different quantities.
double UnitFactor(const std::string& prior_channel, const std::string& prior_unit,
                  const std::string& data_channel, const std::string& data_unit,
                  const std::string& source, std::vector<std::string>* warnings) {
  if (prior_unit == data_unit) return 1.0;
  const auto p = io::LookupUnit(prior_unit);
  const auto d = io::LookupUnit(data_unit);
  if (prior_unit.empty() || data_unit.empty() || !p || !d) {
    warnings->push_back("the prior's channel " + prior_channel + " [" +
                        (prior_unit.empty() ? "unit unknown" : prior_unit) + "] and the data's " +
                        data_channel + " [" + (data_unit.empty() ? "unit unknown" : data_unit) +
                        "]: units not checked, S taken as it is (give --aux-units)");
    return 1.0;
  }
  if (p->quantity != d->quantity) {
    throw InputError("the prior's channel " + prior_channel + " is in " + prior_unit +
                         " but the data's " + data_channel + " is in " + data_unit +
                         ": not the same quantity, its S cannot be reused",
                     source);
  }
  return d->to_base / p->to_base;  // S·u is the same nT: S_data = S_prior · (data unit / prior)
}

}  // namespace

FixRequest ParseFixItems(const std::vector<std::string>& items) {
  FixRequest r;
  for (const std::string& text : items) {
    for (const std::string& item : SplitComma(text)) {
      if (IsGroupName(item)) {
        const ParameterGroups g = ParseParameterGroups(item);
        r.hold.scale |= g.scale;
        r.hold.angles |= g.angles;
        r.hold.bias |= g.bias;
        r.hold.channels |= g.channels;
      } else {
        r.fixed.push_back(ParseFixedParameter(item));
      }
    }
  }
  return r;
}

std::vector<std::string> FixableParameterNames(const std::vector<std::string>& channels) {
  std::vector<std::string> names = SensorModel::ParameterNames(channels);
  for (const char* t : {"tau_s", "k_x_per_degC", "k_y_per_degC", "k_z_per_degC"}) {
    names.emplace_back(t);
  }
  return names;
}

std::vector<std::string> UnknownFixedNames(const FixRequest& request,
                                           const std::vector<std::string>& channels) {
  const std::vector<std::string> valid = FixableParameterNames(channels);
  std::vector<std::string> unknown;
  for (const FixedParameter& f : request.fixed) {
    if (std::find(valid.begin(), valid.end(), f.name) == valid.end()) unknown.push_back(f.name);
  }
  return unknown;
}

AlignedPrior AlignPrior(const CalibrationFile& prior, const std::vector<std::string>& channels,
                        const std::vector<std::string>& channel_units, const std::string& source) {
  const FitResult& level = prior.Selected();
  const std::vector<std::string>& names = prior.meta.channel_names;
  AlignedPrior out;
  out.model = level.model;
  out.model.s_nT_per_unit = Eigen::Matrix3Xd::Zero(3, static_cast<Eigen::Index>(channels.size()));
  std::vector<bool> matched(channels.size(), false);
  out.prior_channel.assign(channels.size(), -1);
  out.unit_factor.assign(channels.size(), 0.0);
  for (std::size_t p = 0; p < names.size(); ++p) {
    const int c = MatchChannel(names[p], channels);
    if (c < 0 || matched[static_cast<std::size_t>(c)]) {
      out.dropped.push_back(names[p]);
      continue;
    }
    matched[static_cast<std::size_t>(c)] = true;
    const std::string pu = p < prior.meta.channel_units.size() ? prior.meta.channel_units[p] : "";
    const std::string du = static_cast<std::size_t>(c) < channel_units.size()
                               ? channel_units[static_cast<std::size_t>(c)]
                               : "";
    const double factor =
        UnitFactor(names[p], pu, channels[static_cast<std::size_t>(c)], du, source, &out.warnings);
    out.model.s_nT_per_unit.col(c) =
        level.model.s_nT_per_unit.col(static_cast<Eigen::Index>(p)) * factor;
    out.prior_channel[static_cast<std::size_t>(c)] = static_cast<int>(p);
    out.unit_factor[static_cast<std::size_t>(c)] = factor;
  }
  for (std::size_t c = 0; c < channels.size(); ++c) {
    if (!matched[c]) out.not_in_prior.push_back(channels[c]);
  }
  return out;
}

Eigen::MatrixXd AlignPriorCovariance(const Eigen::MatrixXd& covariance,
                                     const AlignedPrior& aligned) {
  const int kd = static_cast<int>(aligned.prior_channel.size());
  const Eigen::Index np = covariance.rows();
  if (covariance.cols() != np || np < param::kFirstS || (np - param::kFirstS) % 3 != 0) {
    throw InputError("the prior's covariance is not square over 9 + 3K parameters");
  }
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(NumParameters(kd), np);
  j.topLeftCorner(param::kFirstS, param::kFirstS).setIdentity();
  for (int c = 0; c < kd; ++c) {
    const int p = aligned.prior_channel[static_cast<std::size_t>(c)];
    if (p < 0) continue;
    if (param::S(p, 2) >= np) throw InputError("the prior's covariance lacks a channel's S");
    for (int a = 0; a < 3; ++a) {
      j(param::S(c, a), param::S(p, a)) = aligned.unit_factor[static_cast<std::size_t>(c)];
    }
  }
  return j * covariance * j.transpose();
}

StagedFit PrepareStagedFit(const std::string& prior_file, const FixRequest& request,
                           const std::vector<std::string>& channels,
                           const std::vector<std::string>& channel_units, FitOptions* fit) {
  if (prior_file.empty())
    return PrepareStagedFit(nullptr, "", request, channels, channel_units, fit);
  const CalibrationFile prior = ReadCalibrationJson(prior_file);
  StagedFit out = PrepareStagedFit(&prior, prior_file, request, channels, channel_units, fit);
  out.record.prior_sha256 = prior_file == "-" ? "" : io::Sha256HexOfFile(prior_file);
  return out;
}

StagedFit PrepareStagedFit(const CalibrationFile* prior_calibration, const std::string& prior_file,
                           const FixRequest& request, const std::vector<std::string>& channels,
                           const std::vector<std::string>& channel_units, FitOptions* fit) {
  StagedFit out;
  StagedFitRecord& rec = out.record;
  rec.hold = request.hold;
  rec.fixed = request.fixed;
  fit->hold = request.hold;
  fit->fixed = request.fixed;
  if (prior_calibration == nullptr) {
    if (request.hold.Any()) {
      out.warnings.push_back("--fix " + ToString(request.hold) +
                             " without --prior holds them at nominal values (scale 1, angles 0, "
                             "bias 0, S 0)");
    }
    return out;
  }

  const CalibrationFile& prior = *prior_calibration;
  const FitResult& level = prior.Selected();
  AlignedPrior aligned = AlignPrior(prior, channels, channel_units, prior_file);
  fit->prior = aligned.model;
  rec.prior_file = prior_file;
  rec.prior_level = std::string(ToString(level.level));
  rec.dropped_prior_channels = aligned.dropped;
  rec.channels_not_in_prior = aligned.not_in_prior;
  out.warnings = std::move(aligned.warnings);
  const std::string who = "the prior calibration " + prior_file;
  for (const std::string& c : aligned.dropped) {
    out.warnings.push_back(who + " has channel " + c +
                           " that the data lack (no channel of that name): its S is dropped");
  }
  if (request.hold.channels) {
    for (const std::string& c : aligned.not_in_prior) {
      out.warnings.push_back("channel " + c + " is not in " + prior_file +
                             ": its S is held at 0 (--fix channels)");
    }
  }
  if (level.reference == ReferenceMode::kUnknownConstant && request.hold.scale &&
      fit->reference == ReferenceMode::kGiven) {
    out.warnings.push_back(
        who +
        " was fitted with an unknown constant |B|, so its scale factors are relative "
        "(a = 1 by convention): holding them against a known reference leaves the overall "
        "scale error in the residual; hold angles,bias only, or fit the prior against a "
        "known reference");
  }
  const bool takes_values =
      request.hold.Any() || fit->level != ModelLevel::kFull ||
      std::any_of(request.fixed.begin(), request.fixed.end(),
                  [](const FixedParameter& f) { return !f.value.has_value(); });
  if (!takes_values) {
    out.warnings.push_back(who +
                           " is not used: the level fits every parameter and --fix holds "
                           "none at the prior's value (e.g. --fix shape,bias)");
  }
  return out;
}

}  // namespace magcal::workflow
