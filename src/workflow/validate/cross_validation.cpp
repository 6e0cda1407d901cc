#include "magcal/workflow/validate/cross_validation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "magcal/core/error.h"
#include "magcal/io/csv_writer.h"
#include "magcal/workflow/apply/level_terms.h"

namespace magcal::workflow {

double MagnitudeRmse(const SensorModel& model, const Dataset& data) {
  const Eigen::Index n = data.size();
  if (n == 0) return 0.0;
  const Eigen::Matrix3d a = model.Correction();
  Eigen::VectorXd mag(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Vector3d c = model.bias_nT;
    if (model.num_channels() > 0) c += model.s_nT_per_unit * data.aux.col(i);
    mag[i] = (a * (data.raw_nT.col(i) - c)).norm();
  }
  const Eigen::VectorXd r = data.has_reference() ? Eigen::VectorXd(mag - data.ref_nT)
                                                 : Eigen::VectorXd(mag.array() - mag.mean());
  return std::sqrt(r.squaredNorm() / static_cast<double>(n));
}

namespace {

/// The binned calibration's RMSE on `data`: each sample under its bin's model.
double BinnedRmse(const CalibrationBins& bins, const Dataset& data, const Eigen::VectorXd& values) {
  const std::vector<int> bin_of = SampleBins(bins, data, values);
  double ss = 0.0;
  Eigen::Index outside = 0;
  for (std::size_t j = 0; j < bins.bins.size(); ++j) {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index i = 0; i < data.size(); ++i) {
      if (bin_of[static_cast<std::size_t>(i)] == static_cast<int>(j)) idx.push_back(i);
    }
    if (idx.empty()) continue;
    Dataset sub;
    sub.raw_nT.resize(3, static_cast<Eigen::Index>(idx.size()));
    sub.aux.resize(data.num_channels(), sub.raw_nT.cols());
    if (data.has_reference()) sub.ref_nT.resize(sub.raw_nT.cols());
    for (Eigen::Index c = 0; c < sub.raw_nT.cols(); ++c) {
      const Eigen::Index i = idx[static_cast<std::size_t>(c)];
      sub.raw_nT.col(c) = data.raw_nT.col(i);
      if (data.num_channels() > 0) sub.aux.col(c) = data.aux.col(i);
      if (data.has_reference()) sub.ref_nT[c] = data.ref_nT[i];
    }
    const double r = MagnitudeRmse(bins.bins[j].model, sub);
    ss += r * r * static_cast<double>(sub.size());
  }
  for (int b : bin_of) outside += b < 0 ? 1 : 0;
  if (outside > 0) {
    throw InputError(std::to_string(outside) + " of " + std::to_string(data.size()) +
                         " samples are in no bin of the binned calibration (" + bins.Describe() +
                         "): it is not applied outside its bins",
                     data.source);
  }
  return std::sqrt(ss / static_cast<double>(std::max<Eigen::Index>(1, data.size())));
}

}  // namespace

double SharedPartRmse(const CalibrationFile& cal, const Dataset& data) {
  if (!cal.bins) throw InputError("the calibration has no bins: there is no shared part");
  const FitResult& level = cal.Selected();
  const ParameterGroups& per_bin = cal.bins->per_bin;
  FitOptions fit;
  fit.level = level.level;
  fit.reference = data.has_reference() ? ReferenceMode::kGiven : ReferenceMode::kUnknownConstant;
  fit.prior = level.model;
  fit.hold = {!per_bin.scale, !per_bin.angles, !per_bin.bias, !per_bin.channels};
  const FitResult r = Calibrate(data, fit);
  return r.summary.IsUsable() ? r.rmse_all_nT : std::nan("");
}

CrossValidationTable CrossValidate(const CalibrationFile& cal, const std::vector<Dataset>& sets,
                                   const CrossValidationOptions& options) {
  const std::vector<Eigen::VectorXd>& bin_values = options.bin_values;
  const bool refit = options.refit_per_bin && cal.bins.has_value();
  CrossValidationTable t;
  for (const auto& l : cal.levels) t.level_names.push_back(std::string(ToString(l.level)));
  t.selected = cal.selected;
  if (refit) t.level_names.push_back("shared-refit");
  for (const auto& d : sets) {
    if (d.aux_names != cal.meta.channel_names) {
      throw InputError("the data set's channels differ from the calibration's", d.source);
    }
    CrossValidationRow row;
    row.set = d.source;
    row.num_samples = d.size();
    row.rmse_before_nT = MagnitudeRmse(SensorModel::Identity(d.num_channels()), d);
    for (std::size_t l = 0; l < cal.levels.size(); ++l) {
      const bool binned = cal.bins && static_cast<int>(l) == cal.selected;
      const std::size_t s = t.rows.size();
      const Eigen::VectorXd values = s < bin_values.size() ? bin_values[s] : Eigen::VectorXd();
      double rmse = 0.0;
      if (!binned && cal.levels[l].has_bias_drift) {
        Dataset undrifted = d;
        RemoveBiasDrift(cal.levels[l], &undrifted);
        rmse = MagnitudeRmse(cal.levels[l].model, undrifted);
      } else if (!binned) {
        rmse = MagnitudeRmse(cal.levels[l].model, d);
      } else if (!refit) {
        rmse = BinnedRmse(*cal.bins, d, values);
      } else {  // a set outside the bins is judged by the shared part alone
        try {
          rmse = BinnedRmse(*cal.bins, d, values);
        } catch (const InputError&) {
          rmse = std::nan("");
        }
      }
      row.rmse_after_nT.push_back(rmse);
    }
    if (refit) row.rmse_after_nT.push_back(SharedPartRmse(cal, d));
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::string CrossValidationTable::Format() const {
  std::string s;
  char buf[256];
  std::size_t w = 8;
  for (const auto& r : rows) w = std::max(w, r.set.size());
  std::snprintf(buf, sizeof buf, "%-*s %9s %12s", static_cast<int>(w), "data set", "samples",
                "before (nT)");
  s += buf;
  for (std::size_t i = 0; i < level_names.size(); ++i) {
    const std::string h = level_names[i] + (static_cast<int>(i) == selected ? "*" : "") + " (nT)";
    std::snprintf(buf, sizeof buf, " %16s", h.c_str());
    s += buf;
  }
  s += "\n";
  for (const auto& r : rows) {
    std::snprintf(buf, sizeof buf, "%-*s %9lld %12.1f", static_cast<int>(w), r.set.c_str(),
                  static_cast<long long>(r.num_samples), r.rmse_before_nT);
    s += buf;
    for (double v : r.rmse_after_nT) {
      std::snprintf(buf, sizeof buf, " %16.1f", v);
      s += buf;
    }
    s += "\n";
  }
  s += "RMSE of |B| - R after applying each level (* = the calibration's selected level).\n";
  return s;
}

std::string CrossValidationTable::FormatCsv() const {
  std::vector<std::string> h = {"set", "num_samples", "rmse_before_nT"};
  for (const auto& l : level_names) h.push_back("rmse_after_" + l + "_nT");
  std::string s = io::HeaderLine(h);
  for (const auto& r : rows) {
    io::AppendField(&s, r.set);
    s += "," + std::to_string(r.num_samples) + ",";
    io::AppendNumber(&s, r.rmse_before_nT, 3);
    for (double v : r.rmse_after_nT) {
      s += ",";
      io::AppendNumber(&s, v, 3);
    }
    s += "\n";
  }
  return s;
}

}  // namespace magcal::workflow
