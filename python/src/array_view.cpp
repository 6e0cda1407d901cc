#include "array_view.h"

#include <cstdint>

namespace magcal::python {

namespace {

std::string ShapeOf(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    shape += (d ? ", " : "") + std::to_string(a.shape(d));
  }
  return shape + (a.ndim() == 1 ? ",)" : ")");
}

/// True if `a` is native float64, aligned, with strides ≥ 0 that are whole doubles.
bool InPlace(const py::array& a) {
  if (!py::isinstance<py::array_t<double>>(a)) return false;
  if (reinterpret_cast<std::uintptr_t>(a.data()) % alignof(double) != 0) return false;
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    const py::ssize_t s = a.strides(d);
    if (s < 0 || s % static_cast<py::ssize_t>(sizeof(double)) != 0) return false;
  }
  return true;
}

Eigen::Index Stride(const py::array& a, int d) {
  return static_cast<Eigen::Index>(a.strides(d) / static_cast<py::ssize_t>(sizeof(double)));
}

}  // namespace

py::array ArrayDataset::Usable(const py::object& obj, bool* copied) {
  py::array a = py::array::ensure(obj);
  if (!a) throw InputError("expected an array, got " + std::string(py::str(obj.get_type())));
  *copied = !InPlace(a);
  if (*copied) {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
    if (!a) throw InputError("the array cannot be converted to float64");
  }
  keep_.push_back(a);
  return a;
}

StridedArray ArrayDataset::Matrix(const py::object& obj, Eigen::Index axes,
                                  const std::string& name) {
  StridedArray s;
  const py::array a = Usable(obj, &s.copied);
  s.data = static_cast<const double*>(a.data());
  const Eigen::Index n = raw_.cols;  // 0 while raw_nT itself is read
  if (a.ndim() == 1 && axes < 0) {   // one channel
    s.rows = 1;
    s.cols = a.shape(0);
    s.outer = Stride(a, 0);
    return s;
  }
  if (a.ndim() != 2) {
    throw InputError(name + " must be a 2-D array, got shape " + ShapeOf(a));
  }
  const Eigen::Index r0 = a.shape(0), r1 = a.shape(1);
  // Samples along the first axis unless the array only fits the other way: (3, N) for raw_nT,
  // (K, N) for channels whose first axis is not N.
  const bool rows_are_samples = axes > 0 ? r1 == axes : (n == 0 || r0 == n || r1 != n);
  if (axes > 0 && r1 != axes && r0 != axes) {
    throw InputError(name + " must be an (N, 3) or (3, N) array, got shape " + ShapeOf(a));
  }
  s.rows = rows_are_samples ? r1 : r0;
  s.cols = rows_are_samples ? r0 : r1;
  s.outer = Stride(a, rows_are_samples ? 0 : 1);
  s.inner = Stride(a, rows_are_samples ? 1 : 0);
  return s;
}

StridedArray ArrayDataset::Series(const py::object& obj, Eigen::Index n, const std::string& name) {
  StridedArray s;
  const py::array a = Usable(obj, &s.copied);
  if (a.ndim() != 1) {
    throw InputError(name + " must be a 1-D array, got shape " + ShapeOf(a));
  }
  if (a.shape(0) != n) {
    throw InputError(name + " has " + std::to_string(a.shape(0)) + " values but raw_nT has " +
                     std::to_string(n) + " rows");
  }
  s.data = static_cast<const double*>(a.data());
  s.rows = 1;
  s.cols = n;
  s.outer = Stride(a, 0);
  return s;
}

ArrayDataset::ArrayDataset(const py::object& raw_nT, const py::object& channels,
                           std::vector<std::string> channel_names, const py::object& reference_nT,
                           const py::object& time_s, std::string source)
    : names_(std::move(channel_names)), source_(std::move(source)) {
  raw_ = Matrix(raw_nT, 3, "raw_nT");
  const Eigen::Index n = raw_.cols;
  if (!channels.is_none()) {
    aux_ = Matrix(channels, -1, "channels");
    has_aux_ = true;
    if (aux_.cols != n) {
      throw InputError("channels has " + std::to_string(aux_.cols) + " rows but raw_nT has " +
                       std::to_string(n));
    }
  }
  if (names_.empty()) {
    for (Eigen::Index c = 0; c < aux_.rows; ++c) names_.push_back("u" + std::to_string(c));
  }
  if (static_cast<Eigen::Index>(names_.size()) != aux_.rows) {
    throw InputError(std::to_string(names_.size()) + " channel names for " +
                     std::to_string(aux_.rows) + " channels");
  }
  if (!reference_nT.is_none()) {
    ref_ = Series(reference_nT, n, "reference_nT");
    has_ref_ = true;
  }
  if (!time_s.is_none()) {
    time_ = Series(time_s, n, "time_s");
    has_time_ = true;
  }
}

DatasetView ArrayDataset::View() const {
  using S = DatasetView::Strides;
  const DatasetView::FieldMap raw(raw_.data, 3, raw_.cols, S(raw_.outer, raw_.inner));
  const DatasetView::ChannelMap aux(aux_.data, aux_.rows, has_aux_ ? aux_.cols : 0,
                                    S(aux_.outer, aux_.inner));
  const DatasetView::SeriesMap ref(ref_.data, has_ref_ ? ref_.cols : 0,
                                   Eigen::InnerStride<>(ref_.outer));
  const DatasetView::SeriesMap time(time_.data, has_time_ ? time_.cols : 0,
                                    Eigen::InnerStride<>(time_.outer));
  return DatasetView(raw, aux, names_, ref, time, source_);
}

py::dict ArrayDataset::Layout() const {
  auto word = [](bool present, const StridedArray& s) {
    return present ? (s.copied ? "copy" : "view") : "none";
  };
  py::dict out;
  out["raw_nT"] = word(true, raw_);
  out["channels"] = word(has_aux_, aux_);
  out["reference_nT"] = word(has_ref_, ref_);
  out["time_s"] = word(has_time_, time_);
  return out;
}

}  // namespace magcal::python
