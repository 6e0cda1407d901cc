#pragma once
// A calibration data set: magnetometer samples, the telemetry channels the time-varying bias is
// linear in, and (optionally) the reference magnitude at each sample. Structure of arrays, one
// column per sample, so a sample's three axes are contiguous.
//
// Dataset owns its arrays; DatasetView is the non-owning, strided view of the same arrays that
// the estimation reads (Calibrate, the partial sums), so arrays held elsewhere (numpy buffers,
// memory-mapped files) are fitted without a copy. A Dataset converts to a DatasetView implicitly.

#include <Eigen/Core>
#include <string>
#include <string_view>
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

/// A non-owning view of a data set's arrays: the same fields as Dataset (same units, frames and
/// meaning), each a strided map, so the element (axis a, sample i) of raw_nT may sit anywhere
/// `a·inner + i·outer` doubles from the start (a row-major (N, 3) array, a (3, N) one, a column
/// slice of a wider table). The arrays and the names must outlive the view. Copyable, not
/// assignable (a map's assignment would write through it).
struct DatasetView {
  using Strides = Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>;
  /// 3×N (or K×N) with outer stride between samples and inner stride between axes (doubles).
  using FieldMap = Eigen::Map<const Eigen::Matrix3Xd, 0, Strides>;
  using ChannelMap = Eigen::Map<const Eigen::MatrixXd, 0, Strides>;
  /// N values, `stride` doubles apart.
  using SeriesMap = Eigen::Map<const Eigen::VectorXd, 0, Eigen::InnerStride<>>;

  /// Views of a Dataset's arrays (implicit: every function taking a view takes a Dataset).
  DatasetView(const Dataset& data);  // NOLINT(google-explicit-constructor)
  /// Views of arrays held elsewhere; empty maps (size 0) for absent time, channels (K = 0) or
  /// reference. `aux_names` (K names) must outlive the view.
  DatasetView(const FieldMap& raw_nT, const ChannelMap& aux,
              const std::vector<std::string>& aux_names, const SeriesMap& ref_nT,
              const SeriesMap& time_s, std::string_view source);
  DatasetView(const DatasetView&) = default;
  DatasetView& operator=(const DatasetView&) = delete;

  SeriesMap time_s;                           ///< sample times (s); empty or N long
  FieldMap raw_nT;                            ///< 3×N raw readings, sensor frame (nT)
  ChannelMap aux;                             ///< K×N channels, own units
  const std::vector<std::string>& aux_names;  ///< K channel names
  SeriesMap ref_nT;         ///< N reference magnitudes |B| (nT); empty: unknown constant
  std::string_view source;  ///< where the data came from, for messages

  Eigen::Index size() const { return raw_nT.cols(); }
  int num_channels() const { return static_cast<int>(aux.rows()); }
  bool has_reference() const { return ref_nT.size() > 0; }
  /// Sample i's raw reading (nT) and channel values (K, written to `u`), whatever the strides.
  Eigen::Vector3d Raw(Eigen::Index i) const { return raw_nT.col(i); }
  void Channels(Eigen::Index i, double* u) const {
    for (Eigen::Index c = 0; c < aux.rows(); ++c) u[c] = aux(c, i);
  }
  /// As Dataset::Validate.
  void Validate() const;
  /// An owning copy (e.g. of the samples a subsample keeps).
  Dataset ToDataset() const;
};

}  // namespace magcal
