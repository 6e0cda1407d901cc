#pragma once
// Internal helpers of the diagnostics (the thresholds are public, diagnostics.h).
#include <optional>
#include <vector>

#include "magcal/estimation/diagnostics.h"
#include "normal_equations.h"

namespace magcal::estimation_detail {

/// Per-channel mean, standard deviation, RMS and the correlation matrix over the selection.
struct ChannelStats {
  Eigen::VectorXd mean, stddev, rms;
  Eigen::MatrixXd correlation;
};
ChannelStats ComputeChannelStats(const DatasetView& data, const SampleSelection& selection);

/// Excitation and collinearity checks (meaningful for the full model only).
void CheckChannels(const ChannelStats& stats, const std::vector<std::string>& names,
                   std::vector<Diagnostic>* out);

/// Coverage accumulated over a selection.
class CoverageAccumulator {
 public:
  void Add(const Eigen::Vector3d& field_nT);
  void Merge(const CoverageAccumulator& other);
  DirectionCoverage Result() const;
  /// Flat form: 72 cell counts, Σn (3), Σnnᵀ (9, column-major), count (85 values).
  Eigen::VectorXd ToVector() const;
  static CoverageAccumulator FromVector(const Eigen::Ref<const Eigen::VectorXd>& v);

 private:
  std::vector<long long> cells_ = std::vector<long long>(72, 0);
  Eigen::Matrix3d scatter_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  long long count_ = 0;
};

void CheckCoverage(const DirectionCoverage& coverage, std::vector<Diagnostic>* out);

/// A warning if a fitted scale factor is implausible (kScaleFactorWarn), else nothing.
std::optional<Diagnostic> ScaleFactorDiagnostic(const SensorModel& model);

Diagnostic MakeDiagnostic(DiagnosticSeverity severity, std::string code, std::string message,
                          double value, double threshold);

}  // namespace magcal::estimation_detail
