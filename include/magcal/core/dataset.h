#pragma once
// A calibration data set: magnetometer samples, the telemetry channels the time-varying bias is
// linear in, and (optionally) the reference magnitude at each sample. Structure of arrays, one
// column per sample, so a sample's three axes are contiguous.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace magcal {

struct Dataset {
  /// Sample times (s): Unix UTC seconds, or seconds from an arbitrary start. Empty or N long.
  Eigen::VectorXd time_s;
  /// 3×N raw magnetometer readings in the sensor frame (nT).
  Eigen::Matrix3Xd raw_nT = Eigen::Matrix3Xd(3, 0);
  /// K×N telemetry channels, each in its own unit (A, V, degC, ...). K may be 0.
  Eigen::MatrixXd aux = Eigen::MatrixXd(0, 0);
  /// K channel names, in the order of aux's rows.
  std::vector<std::string> aux_names;
  /// N reference field magnitudes |B| (nT); empty when the magnitude is unknown but constant.
  Eigen::VectorXd ref_nT;
  /// Where the data came from (a file name), for messages.
  std::string source;

  Eigen::Index size() const { return raw_nT.cols(); }
  int num_channels() const { return static_cast<int>(aux.rows()); }
  bool has_reference() const { return ref_nT.size() > 0; }

  /// Throws InputError naming the source and the first offending sample and column if the sizes
  /// disagree or any value is not finite (a reference magnitude must also be > 0).
  void Validate() const;

  /// The samples [begin, begin + count) as a new data set.
  Dataset Slice(Eigen::Index begin, Eigen::Index count) const;
};

}  // namespace magcal
