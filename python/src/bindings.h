#pragma once
// Shared helpers of the Python bindings: numpy arrays <-> Eigen without copies where the layout
// allows. Arrays of samples are (N, 3) or (N, K), C-contiguous float64: exactly Eigen's 3×N or
// K×N column-major layout, so they are mapped, not copied.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <string>

#include "magcal/core/error.h"

namespace magcal {
struct AttitudeReference;
}  // namespace magcal

namespace magcal::python {

namespace py = pybind11;

/// C-contiguous float64; pybind11 converts (copies) anything else, never a C-contiguous float64.
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// (N, 3) rows as a 3×N column-major map (no copy).
inline Eigen::Map<const Eigen::Matrix3Xd> Rows3(const Array& a, const std::string& name) {
  if (a.ndim() != 2 || a.shape(1) != 3) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) {
      shape += (d ? ", " : "") + std::to_string(a.shape(d));
    }
    throw InputError(name + " must be an (N, 3) or (3, N) array, got shape " + shape + ")");
  }
  return {a.data(), 3, static_cast<Eigen::Index>(a.shape(0))};
}

/// (N, K) rows as a K×N column-major map (no copy).
inline Eigen::Map<const Eigen::MatrixXd> RowsK(const Array& a, const std::string& name) {
  if (a.ndim() != 2) {
    throw InputError(name + " must be an (N, K) array, got " + std::to_string(a.ndim()) +
                     " dimensions");
  }
  return {a.data(), static_cast<Eigen::Index>(a.shape(1)), static_cast<Eigen::Index>(a.shape(0))};
}

/// (N,) as a vector map (no copy).
inline Eigen::Map<const Eigen::VectorXd> Vec(const Array& a, const std::string& name) {
  if (a.ndim() != 1) {
    throw InputError(name + " must be a 1-D array, got " + std::to_string(a.ndim()) +
                     " dimensions");
  }
  return {a.data(), static_cast<Eigen::Index>(a.shape(0))};
}

/// A new (N, 3) float64 array and its 3×N map.
inline py::array_t<double> NewRows3(Eigen::Index n) {
  return py::array_t<double>({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(3)});
}
inline Eigen::Map<Eigen::Matrix3Xd> Rows3Mut(py::array_t<double>& a) {
  return {a.mutable_data(), 3, static_cast<Eigen::Index>(a.shape(0))};
}

/// A 3×N (or K×N) Eigen matrix as an (N, 3) (or (N, K)) array (one copy).
inline py::array_t<double> ToRows(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.cols()), static_cast<py::ssize_t>(m.rows())});
  Eigen::Map<Eigen::MatrixXd>(a.mutable_data(), m.rows(), m.cols()) = m;
  return a;
}

void BindCore(py::module_& m);
void BindEstimation(py::module_& m);
void BindPartialSums(py::module_& m);
void BindField(py::module_& m);
void BindOrbit(py::module_& m);
void BindRealtime(py::module_& m);
void BindSim(py::module_& m);
void BindFiles(py::module_& m);
void BindTerms(py::module_& m);
void BindJobs(py::module_& m);

/// The attitude of every sample: (N, 4) quaternion columns read with `convention` (attitude.h),
/// and (N, 3) reference field vectors (nT) in `frame` (bind_terms.cpp).
AttitudeReference MakeAttitude(const Array& quaternions, const std::string& convention,
                               const Array& b_ref_nT, const std::string& frame);

}  // namespace magcal::python
