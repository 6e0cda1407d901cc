// Bindings of the fits beyond the scalar one: the attitude-aided vector fit (vector_calibration.h)
// and the binned fit of parameters that change with time (binned_fit.h, bins.h).
#include <string>
#include <utility>
#include <vector>

#include "bindings.h"
#include "magcal/core/attitude.h"
#include "magcal/core/dataset.h"
#include "magcal/estimation/binned_fit.h"
#include "magcal/estimation/bins.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/vector_calibration.h"

namespace magcal::python {

AttitudeReference MakeAttitude(const Array& quaternions, const std::string& convention,
                               const Array& b_ref_nT, const std::string& frame) {
  if (quaternions.ndim() != 2 || quaternions.shape(1) != 4) {
    throw InputError("attitude must be an (N, 4) array of quaternion columns");
  }
  const Eigen::Index n = static_cast<Eigen::Index>(quaternions.shape(0));
  const AttitudeConvention conv = ParseAttitudeConvention(convention);
  AttitudeReference att;
  att.b_ref_nT = Rows3(b_ref_nT, "b_ref_nT");
  att.frame = frame;
  att.convention = ToString(conv);
  att.q_ref_from_body.resize(4, n);
  const double* q = quaternions.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector4d cols(q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]);
    const double norm = cols.norm();
    if (!(std::abs(norm - 1.0) <= 1e-3)) {
      throw InputError("attitude row " + std::to_string(i) + ": quaternion norm " +
                       std::to_string(norm) + " is not 1 (expected unit quaternions)");
    }
    const Eigen::Quaterniond r = ReferenceFromBody(cols, conv);
    att.q_ref_from_body.col(i) << r.w(), r.x(), r.y(), r.z();
  }
  return att;
}

namespace {

void BindResults(py::module_& m) {
  py::class_<Alignment>(m, "Alignment", R"doc(
The rotation from the attitude's body axes to the sensor axes (attitude-aided vector fit):
R_sensor_from_body = exp([θ]×), raw = T·R·B_body + bias + S·u.)doc")
      .def_readonly("estimated", &Alignment::estimated)
      .def_readonly("rotation_rad", &Alignment::rotation_rad, "θ (3,) rotation vector (rad)")
      .def_readonly("rotation_sigma_rad", &Alignment::rotation_sigma_rad, "1σ of θ (rad)")
      .def_readonly("reference_frame", &Alignment::reference_frame)
      .def_readonly("attitude_convention", &Alignment::attitude_convention)
      .def_readonly("vector_rmse_nT", &Alignment::vector_rmse_nT,
                    "RMS over samples and axes of the body-frame vector residual (nT)")
      .def_readonly("vector_rmse_start_nT", &Alignment::vector_rmse_start_nT)
      .def("sensor_from_body", &Alignment::SensorFromBody, "exp([θ]×) (3, 3)");

  py::class_<VectorFitResult>(m, "VectorFitResult",
                              "The attitude-aided vector fit and the scalar fit that started it.")
      .def_readonly("fit", &VectorFitResult::fit,
                    "T, bias, S (FitResult; fit.alignment holds θ and its 1σ)")
      .def_readonly("scalar", &VectorFitResult::scalar, "the magnitude fit of the start")
      .def_readonly("covariance_with_rotation", &VectorFitResult::covariance_with_rotation,
                    "(9 + 3K + 3)²: packed model then θ (rad)")
      .def_readonly("start_sensor_from_body", &VectorFitResult::start_sensor_from_body,
                    "Wahba rotation of the start (3, 3)")
      .def_readonly("start_rmse_nT", &VectorFitResult::start_rmse_nT)
      .def_property_readonly(
          "misalignment_deg",
          [](const VectorFitResult& r) -> Eigen::Vector3d {
            return r.fit.alignment.rotation_rad * (180.0 / 3.14159265358979323846);
          },
          "θ (3,) in degrees")
      .def_property_readonly(
          "misalignment_sigma_deg",
          [](const VectorFitResult& r) -> Eigen::Vector3d {
            return r.fit.alignment.rotation_sigma_rad * (180.0 / 3.14159265358979323846);
          },
          "1σ of θ in degrees")
      .def("__repr__", [](const VectorFitResult& r) {
        return "<magcal.VectorFitResult " + std::string(ToString(r.fit.summary.status)) +
               " vector_rmse_nT=" + std::to_string(r.fit.alignment.vector_rmse_nT) + ">";
      });

  py::class_<BinInfo>(m, "BinInfo", "One bin: label, bounds [begin_s, end_s), samples.")
      .def_readonly("label", &BinInfo::label)
      .def_readonly("begin_s", &BinInfo::begin_s)
      .def_readonly("end_s", &BinInfo::end_s)
      .def_readonly("column_value", &BinInfo::column_value)
      .def_readonly("num_samples", &BinInfo::num_samples);

  py::class_<BinFit>(m, "BinFit", "One bin's model (shared and own parameters) and its 1σ.")
      .def_readonly("info", &BinFit::info)
      .def_readonly("model", &BinFit::model)
      .def_property_readonly(
          "parameters", [](const BinFit& b) { return b.model.Pack(); },
          "packed parameters (9 + 3K,)")
      .def_readonly("sigma", &BinFit::sigma, "1σ (9 + 3K,) of this bin's model")
      .def_readonly("covariance", &BinFit::covariance)
      .def_readonly("reference_nT", &BinFit::reference_nT)
      .def_readonly("rmse_nT", &BinFit::rmse_nT);

  py::class_<BinnedFitResult>(m, "BinnedFitResult", R"doc(
The joint fit of bins: fit is the whole fit as a FitResult (shared parameters; per-bin ones as
their sample-weighted mean), bins each bin's model with 1σ, per_bin the packed flags of the
parameters estimated per bin.)doc")
      .def_readonly("fit", &BinnedFitResult::fit)
      .def_readonly("per_bin", &BinnedFitResult::per_bin)
      .def_property_readonly("per_bin_groups",
                             [](const BinnedFitResult& r) { return ToString(r.per_bin_groups); })
      .def_property_readonly(
          "bin_kind", [](const BinnedFitResult& r) { return std::string(ToString(r.spec.kind)); })
      .def_readonly("bins", &BinnedFitResult::bins)
      .def_property_readonly(
          "bin_parameters",
          [](const BinnedFitResult& r) {
            const Eigen::Index np = r.fit.model.Pack().size();
            Eigen::MatrixXd p(static_cast<Eigen::Index>(r.bins.size()), np);
            for (std::size_t b = 0; b < r.bins.size(); ++b) {
              p.row(static_cast<Eigen::Index>(b)) = r.bins[b].model.Pack().transpose();
            }
            return p;
          },
          "(bins, 9 + 3K) packed parameters of each bin")
      .def_property_readonly(
          "bin_sigma",
          [](const BinnedFitResult& r) {
            const Eigen::Index np = r.fit.model.Pack().size();
            Eigen::MatrixXd s(static_cast<Eigen::Index>(r.bins.size()), np);
            for (std::size_t b = 0; b < r.bins.size(); ++b) {
              s.row(static_cast<Eigen::Index>(b)) = r.bins[b].sigma.transpose();
            }
            return s;
          },
          "(bins, 9 + 3K) 1σ of each bin's parameters")
      .def("__repr__", [](const BinnedFitResult& r) {
        return "<magcal.BinnedFitResult " + std::to_string(r.bins.size()) + " bins " +
               std::string(ToString(r.fit.summary.status)) +
               " rmse_after_nT=" + std::to_string(r.fit.rmse_after_nT) + ">";
      });
}

}  // namespace

void BindTerms(py::module_& m) { BindResults(m); }

}  // namespace magcal::python
