// The per-bin part of a calibration file: from a fit, bin lookup, checks, and the bins of a
// loaded data set.
#include "magcal/workflow/file/calibration_bins.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "magcal/core/error.h"
#include "magcal/core/time.h"
#include "magcal/workflow/dataset/dataset_reader.h"

namespace magcal::workflow {
namespace {
std::string FormatNumber(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}
}  // namespace

CalibrationBins CalibrationBins::FromFit(const BinnedFitResult& fit) {
  CalibrationBins b;
  b.spec = fit.spec;
  b.per_bin = fit.per_bin_groups;
  b.per_bin_parameters = fit.per_bin;
  b.bins = fit.bins;
  for (BinFit& bf : b.bins) bf.covariance.resize(0, 0);  // the file holds σ only
  return b;
}

int CalibrationBins::Find(double v) const {
  for (std::size_t j = 0; j < bins.size(); ++j) {
    const BinInfo& b = bins[j].info;
    if (spec.kind == BinKind::kColumn ? v == b.column_value : (v >= b.begin_s && v < b.end_s)) {
      return static_cast<int>(j);
    }
  }
  return -1;
}

std::string CalibrationBins::Describe() const {
  if (bins.empty()) return "the calibration has no bins";
  if (spec.kind == BinKind::kColumn) {
    std::string values;
    for (std::size_t j = 0; j < bins.size() && j < 8; ++j) {
      values += (j ? ", " : "") + bins[j].info.label;
    }
    if (bins.size() > 8) values += ", ...";
    return "the calibration has " + std::to_string(bins.size()) + " bins of column '" +
           spec.column + "' (" + values + ")";
  }
  const std::string kind =
      spec.kind == BinKind::kDays
          ? (spec.width_days == 1.0 ? std::string("day") : FormatNumber(spec.width_days) + "-day")
          : std::string(ToString(spec.kind));
  return "the calibration's " + std::to_string(bins.size()) + " " + kind + " bins cover " +
         FormatIso8601Utc(bins.front().info.begin_s, 0) + " .. " +
         FormatIso8601Utc(bins.back().info.end_s, 0) + " (gaps between bins are not covered)";
}

void CalibrationBins::Check(int num_channels, const std::string& source) const {
  if (bins.empty()) throw InputError("$.bins.list: a binned calibration needs bins", source);
  std::string why;
  for (std::size_t j = 0; j < bins.size(); ++j) {
    const std::string where = "$.bins.list[" + std::to_string(j) + "]";
    const BinFit& b = bins[j];
    if (b.model.num_channels() != num_channels || !b.model.IsValid(&why)) {
      throw InputError(where + ": not a valid sensor model" + (why.empty() ? "" : ": " + why),
                       source);
    }
    if (spec.kind != BinKind::kColumn) {
      if (!(std::isfinite(b.info.begin_s) && std::isfinite(b.info.end_s) &&
            b.info.begin_s < b.info.end_s)) {
        throw InputError(where + ": the bounds must be finite with begin_s < end_s", source);
      }
      if (j > 0 && b.info.begin_s < bins[j - 1].info.end_s) {
        throw InputError(where + ": the bins must be sorted and must not overlap", source);
      }
    } else if (!std::isfinite(b.info.column_value)) {
      throw InputError(where + ".column_value: expected a finite number", source);
    }
  }
}

CalibrationBins DriftTruthBins(const SensorModel& truth, const Eigen::Vector3d& drift_nT_per_day,
                               double start_s, const Eigen::VectorXd& time_s) {
  const BinAssignment a = AssignTimeBins(time_s, BinSpec::Parse("day"));
  CalibrationBins out;
  out.spec = a.spec;
  out.per_bin = ParseParameterGroups("bias");
  out.per_bin_parameters.assign(static_cast<std::size_t>(truth.num_parameters()), false);
  for (int j = param::kBiasX; j <= param::kBiasZ; ++j) {
    out.per_bin_parameters[static_cast<std::size_t>(j)] = true;
  }
  std::vector<double> mean_days(a.bins.size(), 0.0);
  for (Eigen::Index i = 0; i < time_s.size(); ++i) {
    const auto j = static_cast<std::size_t>(a.bin_of[static_cast<std::size_t>(i)]);
    mean_days[j] +=
        (time_s[i] - start_s) / kSecondsPerDay / static_cast<double>(a.bins[j].num_samples);
  }
  for (std::size_t j = 0; j < a.bins.size(); ++j) {
    BinFit f;
    f.info = a.bins[j];
    f.model = truth;
    f.model.bias_nT += drift_nT_per_day * mean_days[j];
    f.sigma = Eigen::VectorXd::Zero(truth.num_parameters());
    out.bins.push_back(std::move(f));
  }
  return out;
}

std::string FormatBinsTable(const CalibrationBins& bins,
                            const std::vector<std::string>& channel_names) {
  const std::vector<std::string> names = SensorModel::ParameterNames(channel_names);
  std::vector<int> shown;
  for (std::size_t j = 0; j < bins.per_bin_parameters.size() && j < names.size(); ++j) {
    if (bins.per_bin_parameters[j]) shown.push_back(static_cast<int>(j));
  }
  std::ostringstream os;
  os << "\nPer-bin parameters (" << bins.bins.size() << " bins by "
     << (bins.spec.kind == BinKind::kColumn ? "column " + bins.spec.column
                                            : std::string(ToString(bins.spec.kind)))
     << "; value +/- 1 sigma):\n";
  os << std::left << std::setw(22) << "bin" << std::right << std::setw(8) << "samples"
     << std::setw(10) << "rmse_nT";
  for (int j : shown) os << std::setw(24) << names[static_cast<std::size_t>(j)];
  os << "\n";
  for (const BinFit& b : bins.bins) {
    os << std::left << std::setw(22) << b.info.label << std::right << std::setw(8)
       << b.info.num_samples << std::setw(10) << std::fixed << std::setprecision(1) << b.rmse_nT;
    const Eigen::VectorXd p = b.model.Pack();
    for (int j : shown) {
      const bool small = j < param::kBiasX;  // scales and angles: more digits
      std::ostringstream cell;
      cell << std::fixed << std::setprecision(small ? 6 : 1) << p[j] << " +/- "
           << (j < b.sigma.size() ? b.sigma[j] : 0.0);
      os << std::setw(24) << cell.str();
    }
    os << "\n";
  }
  os.unsetf(std::ios::fixed);
  return os.str();
}

BinAssignment AssignDatasetBins(const Dataset& data, const BinSpec& spec,
                                const Eigen::VectorXd& column_values) {
  if (spec.kind == BinKind::kColumn) return AssignColumnBins(column_values, data.time_s, spec);
  if (data.time_s.size() != data.size()) {
    throw InputError("bins by time need the samples' times: give a time column (--time-col)",
                     data.source);
  }
  return AssignTimeBins(data.time_s, spec);
}

Eigen::VectorXd TakeChannel(LoadedDataset* loaded, const std::string& name) {
  Dataset& d = loaded->data;
  const auto it = std::find(d.aux_names.begin(), d.aux_names.end(), name);
  if (it == d.aux_names.end()) {
    throw InputError("no channel '" + name + "' to take out", d.source);
  }
  const Eigen::Index c = it - d.aux_names.begin();
  const Eigen::VectorXd values = d.aux.row(c).transpose();
  Eigen::MatrixXd rest(d.aux.rows() - 1, d.aux.cols());
  for (Eigen::Index r = 0, o = 0; r < d.aux.rows(); ++r) {
    if (r != c) rest.row(o++) = d.aux.row(r);
  }
  d.aux = std::move(rest);
  d.aux_names.erase(it);
  CalibrationMetadata& m = loaded->meta;
  const auto mi = std::find(m.channel_names.begin(), m.channel_names.end(), name);
  if (mi != m.channel_names.end()) {
    const auto offset = mi - m.channel_names.begin();
    m.channel_names.erase(mi);
    if (offset < static_cast<std::ptrdiff_t>(m.channel_units.size())) {
      m.channel_units.erase(m.channel_units.begin() + offset);
    }
  }
  return values;
}

std::vector<int> SampleBins(const CalibrationBins& bins, const Dataset& data,
                            const Eigen::VectorXd& column_values) {
  const bool by_column = bins.spec.kind == BinKind::kColumn;
  if (by_column && column_values.size() != data.size()) {
    throw InputError("the calibration's bins are values of column '" + bins.spec.column +
                         "': the data set needs that column",
                     data.source);
  }
  if (!by_column && data.time_s.size() != data.size()) {
    throw InputError("the calibration's bins are times: the data set needs a time column",
                     data.source);
  }
  std::vector<int> out(static_cast<std::size_t>(data.size()));
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    out[static_cast<std::size_t>(i)] = bins.Find(by_column ? column_values[i] : data.time_s[i]);
  }
  return out;
}

}  // namespace magcal::workflow
