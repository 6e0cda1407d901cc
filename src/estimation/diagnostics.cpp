#include "diagnostics.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "magcal/core/sphere_grid.h"
#include "magcal/estimation/magnitude_residual.h"

namespace magcal {

int CoverageCell(const Eigen::Vector3d& n) {
  return EqualAreaCell(n, 12, 6);  // 6 bands × 12 sectors
}

DirectionCoverage ComputeDirectionCoverage(const SensorModel& model, const Dataset& data) {
  estimation_detail::CoverageAccumulator acc;
  const int k = data.num_channels();
  Eigen::VectorXd u(k);
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (k > 0) u = data.aux.col(i);
    acc.Add(model.Correct(data.raw_nT.col(i), u));
  }
  return acc.Result();
}

namespace estimation_detail {

std::optional<Diagnostic> ScaleFactorDiagnostic(const SensorModel& model) {
  const double limit = diagnostic_thresholds::kScaleFactorWarn;
  double worst = 1.0;  // the scale farthest from 1 by ratio
  for (double s : {model.a, model.b, model.c}) {
    if (std::max(s, 1.0 / s) > std::max(worst, 1.0 / worst)) worst = s;
  }
  if (!(std::max(worst, 1.0 / worst) > limit)) return std::nullopt;
  std::ostringstream msg;
  msg << "the fitted scale factors (a, b, c) = (" << model.a << ", " << model.b << ", "
      << model.c << ") are more than a factor " << limit
      << " from 1: the reference magnitude or the field unit is probably wrong";
  return MakeDiagnostic(DiagnosticSeverity::kWarning, "scale_factors", msg.str(), worst,
                        worst > 1.0 ? limit : 1.0 / limit);
}

Diagnostic MakeDiagnostic(DiagnosticSeverity severity, std::string code, std::string message,
                          double value, double threshold) {
  Diagnostic d;
  d.severity = severity;
  d.code = std::move(code);
  d.message = std::move(message);
  d.value = value;
  d.threshold = threshold;
  return d;
}

ChannelStats ComputeChannelStats(const Dataset& data, const SampleSelection& selection) {
  const int k = data.num_channels();
  ChannelStats s;
  s.mean = Eigen::VectorXd::Zero(k);
  s.stddev = Eigen::VectorXd::Zero(k);
  s.rms = Eigen::VectorXd::Zero(k);
  s.correlation = Eigen::MatrixXd::Identity(k, k);
  if (k == 0) return s;
  // Plain loops over the column-major K×N array: a few FMAs per sample, no temporaries.
  const double* aux = data.aux.data();
  Eigen::Index n = 0;
  std::vector<double> mean(static_cast<std::size_t>(k), 0.0);
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (!selection.Uses(i)) continue;
    const double* u = aux + static_cast<std::ptrdiff_t>(k) * i;
    for (int c = 0; c < k; ++c) mean[static_cast<std::size_t>(c)] += u[c];
    ++n;
  }
  if (n == 0) return s;
  for (int c = 0; c < k; ++c)
    s.mean[c] = mean[static_cast<std::size_t>(c)] / static_cast<double>(n);
  std::vector<double> acc(static_cast<std::size_t>(k * k), 0.0), dev(static_cast<std::size_t>(k));
  for (Eigen::Index i = 0; i < data.size(); ++i) {
    if (!selection.Uses(i)) continue;
    const double* u = aux + static_cast<std::ptrdiff_t>(k) * i;
    for (int c = 0; c < k; ++c) dev[static_cast<std::size_t>(c)] = u[c] - s.mean[c];
    for (int c = 0; c < k; ++c) {
      for (int l = 0; l <= c; ++l) {
        acc[static_cast<std::size_t>(c * k + l)] +=
            dev[static_cast<std::size_t>(c)] * dev[static_cast<std::size_t>(l)];
      }
    }
  }
  Eigen::MatrixXd cov(k, k);
  for (int c = 0; c < k; ++c) {
    for (int l = 0; l <= c; ++l) {
      cov(c, l) = cov(l, c) = acc[static_cast<std::size_t>(c * k + l)] / static_cast<double>(n);
    }
  }
  for (int c = 0; c < k; ++c) {
    s.stddev[c] = std::sqrt(cov(c, c));
    s.rms[c] = std::sqrt(cov(c, c) + s.mean[c] * s.mean[c]);
  }
  for (int c = 0; c < k; ++c) {
    for (int l = 0; l < k; ++l) {
      if (c == l) continue;
      const double den = s.stddev[c] * s.stddev[l];
      s.correlation(c, l) = den > 0 ? cov(c, l) / den : 0.0;
    }
  }
  return s;
}

void CheckChannels(const ChannelStats& stats, const std::vector<std::string>& names,
                   std::vector<Diagnostic>* out) {
  namespace th = diagnostic_thresholds;
  const int k = static_cast<int>(stats.mean.size());
  std::vector<bool> dead(static_cast<std::size_t>(k), false);
  for (int c = 0; c < k; ++c) {
    const double rel = stats.rms[c] > 0 ? stats.stddev[c] / stats.rms[c] : 0.0;
    if (rel <= th::kChannelExcitationError) {
      dead[static_cast<std::size_t>(c)] = true;
      std::ostringstream m;
      m << "telemetry channel '" << names[static_cast<std::size_t>(c)] << "' never changes (std "
        << stats.stddev[c] << ", mean " << stats.mean[c]
        << "): its S terms cannot be told from the bias. Drop it from the channel list, or use "
           "data where it varies";
      out->push_back(MakeDiagnostic(DiagnosticSeverity::kError, "channel_excitation", m.str(), rel,
                                    th::kChannelExcitationError));
    }
  }
  for (int c = 0; c < k; ++c) {
    for (int l = c + 1; l < k; ++l) {
      if (dead[static_cast<std::size_t>(c)] || dead[static_cast<std::size_t>(l)]) continue;
      const double r = std::abs(stats.correlation(c, l));
      if (r <= th::kCollinearWarn) continue;
      const bool error = r > th::kCollinearError;
      std::ostringstream m;
      m << "telemetry channels '" << names[static_cast<std::size_t>(c)] << "' and '"
        << names[static_cast<std::size_t>(l)] << "' are collinear (|correlation| " << r
        << "): their S columns "
        << (error ? "cannot be separated. Drop one of them, or combine them into one channel"
                  : "are poorly separated; expect large, correlated uncertainties");
      out->push_back(MakeDiagnostic(
          error ? DiagnosticSeverity::kError : DiagnosticSeverity::kWarning, "collinear_channels",
          m.str(), r, error ? th::kCollinearError : th::kCollinearWarn));
    }
  }
}

void CoverageAccumulator::Add(const Eigen::Vector3d& field_nT) {
  const double norm = field_nT.norm();
  if (!(norm > 0) || !std::isfinite(norm)) return;
  const Eigen::Vector3d n = field_nT / norm;
  ++cells_[static_cast<std::size_t>(CoverageCell(n))];
  scatter_.noalias() += n * n.transpose();
  sum_ += n;
  ++count_;
}

void CoverageAccumulator::Merge(const CoverageAccumulator& other) {
  for (std::size_t c = 0; c < cells_.size(); ++c) cells_[c] += other.cells_[c];
  scatter_ += other.scatter_;
  sum_ += other.sum_;
  count_ += other.count_;
}

Eigen::VectorXd CoverageAccumulator::ToVector() const {
  Eigen::VectorXd v(85);
  for (std::size_t c = 0; c < 72; ++c)
    v[static_cast<Eigen::Index>(c)] = static_cast<double>(cells_[c]);
  v.segment<3>(72) = sum_;
  v.segment<9>(75) = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(scatter_.data());
  v[84] = static_cast<double>(count_);
  return v;
}

CoverageAccumulator CoverageAccumulator::FromVector(const Eigen::Ref<const Eigen::VectorXd>& v) {
  CoverageAccumulator a;
  if (v.size() != 85) return a;
  for (std::size_t c = 0; c < 72; ++c)
    a.cells_[c] = static_cast<long long>(v[static_cast<Eigen::Index>(c)]);
  a.sum_ = v.segment<3>(72);
  for (int j = 0; j < 9; ++j) a.scatter_(j % 3, j / 3) = v[75 + j];
  a.count_ = static_cast<long long>(v[84]);
  return a;
}

DirectionCoverage CoverageAccumulator::Result() const {
  DirectionCoverage c;
  if (count_ == 0) return c;
  int hit = 0;
  for (long long v : cells_) hit += v > 0 ? 1 : 0;
  c.cell_fraction = hit / 72.0;
  // Centred: a cone of directions (a spin about one axis) leaves n·e constant along the axis e,
  // and a constant cannot be told from the bias along e.
  const Eigen::Vector3d mean = sum_ / static_cast<double>(count_);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter_ / static_cast<double>(count_) -
                                                     mean * mean.transpose());
  c.min_eigenvalue = std::max(0.0, eig.eigenvalues()[0]);
  c.least_covered_axis = eig.eigenvectors().col(0);
  return c;
}

void CheckCoverage(const DirectionCoverage& cov, std::vector<Diagnostic>* out) {
  namespace th = diagnostic_thresholds;
  std::ostringstream axis;
  axis << "(" << cov.least_covered_axis.x() << ", " << cov.least_covered_axis.y() << ", "
       << cov.least_covered_axis.z() << ")";
  if (cov.min_eigenvalue < th::kCoverageEigenError) {
    out->push_back(MakeDiagnostic(
        DiagnosticSeverity::kError, "coverage",
        "the field directions lie almost in one plane or a small arc (smallest direction-scatter "
        "eigenvalue " +
            std::to_string(cov.min_eigenvalue) + ", least covered sensor axis " + axis.str() +
            "): scales and biases along that axis cannot be determined. Rotate the sensor (or "
            "use a longer pass) so the field sweeps more directions",
        cov.min_eigenvalue, th::kCoverageEigenError));
  } else if (cov.min_eigenvalue < th::kCoverageEigenWarn) {
    out->push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "coverage",
        "the field directions are concentrated (smallest direction-scatter eigenvalue " +
            std::to_string(cov.min_eigenvalue) + ", least covered sensor axis " + axis.str() +
            "): parameters along that axis are weakly determined; more rotation would help",
        cov.min_eigenvalue, th::kCoverageEigenWarn));
  }
  if (cov.cell_fraction < th::kCoverageCellFractionWarn) {
    out->push_back(MakeDiagnostic(
        DiagnosticSeverity::kWarning, "coverage",
        "the field visited only " + std::to_string(static_cast<int>(cov.cell_fraction * 72 + 0.5)) +
            " of 72 equal-area sky cells: more varied orientations would make the fit robust",
        cov.cell_fraction, th::kCoverageCellFractionWarn));
  }
}

}  // namespace estimation_detail
}  // namespace magcal
