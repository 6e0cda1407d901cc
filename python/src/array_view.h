#pragma once
// numpy arrays as a DatasetView, without a copy where the layout allows: a float64 array with
// aligned, non-negative strides that are whole doubles (C- or F-contiguous, a slice, a column of
// a wider table, a broadcast constant) is read in place, whatever its axis order ((N, 3) or
// (3, N)); anything else (float32, integers, byte-swapped, negative strides) is converted once to
// C-contiguous float64, and the copy is kept alive by the ArrayDataset.
#include <array>
#include <string>
#include <vector>

#include "bindings.h"
#include "magcal/core/dataset.h"

namespace magcal::python {

/// One array as a strided map's parameters (strides in doubles).
struct StridedArray {
  const double* data = nullptr;
  Eigen::Index rows = 0, cols = 0;    ///< rows: axes / channels (3, K); cols: samples (N)
  Eigen::Index outer = 1, inner = 1;  ///< stride between samples, between axes
  bool copied = false;                ///< converted (not the caller's buffer)
};

/// Arrays of one data set; build with the GIL held, then View() may be used without it.
class ArrayDataset {
 public:
  /// raw_nT (N, 3) or (3, N); channels None, (N,), (N, K) or (K, N); reference_nT and time_s
  /// None or (N,). Throws InputError on shapes that do not fit.
  ArrayDataset(const py::object& raw_nT, const py::object& channels,
               std::vector<std::string> channel_names, const py::object& reference_nT,
               const py::object& time_s, std::string source);
  DatasetView View() const;
  /// "view" or "copy" for raw_nT, channels, reference_nT, time_s (absent: "none").
  py::dict Layout() const;

 private:
  StridedArray Matrix(const py::object& a, Eigen::Index axes, const std::string& name);
  StridedArray Series(const py::object& a, Eigen::Index n, const std::string& name);
  py::array Usable(const py::object& a, bool* copied);

  std::vector<py::array> keep_;
  std::vector<std::string> names_;
  std::string source_;
  StridedArray raw_, aux_, ref_, time_;
  bool has_aux_ = false, has_ref_ = false, has_time_ = false;
};

}  // namespace magcal::python
