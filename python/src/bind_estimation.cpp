// Bindings of the estimation module: options, fit results, calibrate.
#include "bindings.h"
#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/model_selection.h"

namespace magcal::python {

namespace {

FitOptions MakeOptions(const std::string& level, const std::string& reference,
                       const std::string& loss, double loss_scale_nT,
                       double outlier_threshold_sigma, int max_iterations,
                       double function_tolerance, double parameter_tolerance, int threads,
                       bool start_from_identity) {
  FitOptions o;
  if (level != "all") o.level = ParseModelLevel(level);
  if (reference == "given") {
    o.reference = ReferenceMode::kGiven;
  } else if (reference == "unknown") {
    o.reference = ReferenceMode::kUnknownConstant;
  } else {
    throw InputError("unknown reference mode '" + reference + "' (expected given or unknown)");
  }
  o.loss = ParseLossFunction(loss);
  o.loss_scale_nT = loss_scale_nT;
  o.outlier_threshold_sigma = outlier_threshold_sigma;
  o.max_iterations = max_iterations;
  o.function_tolerance = function_tolerance;
  o.parameter_tolerance = parameter_tolerance;
  o.num_threads = threads;
  o.start_from_identity = start_from_identity;
  std::string why;
  if (!o.IsValid(&why)) throw InputError("fit options: " + why);
  return o;
}

py::dict DiagnosticDict(const Diagnostic& d) {
  py::dict out;
  out["severity"] = std::string(ToString(d.severity));
  out["code"] = d.code;
  out["message"] = d.message;
  out["value"] = d.value;
  out["threshold"] = d.threshold;
  return out;
}

py::dict FitDict(const FitResult& r) {
  py::dict out;
  out["level"] = std::string(ToString(r.level));
  out["status"] = std::string(ToString(r.summary.status));
  out["message"] = r.summary.message;
  out["iterations"] = r.summary.iterations;
  out["initial_cost"] = r.summary.initial_cost;
  out["final_cost"] = r.summary.final_cost;
  out["time_s"] = r.summary.time_s;
  out["channel_names"] = r.channel_names;
  out["parameter_names"] = r.parameter_names;
  py::dict params, sigma;
  const Eigen::VectorXd p = r.model.Pack();
  for (std::size_t j = 0; j < r.parameter_names.size(); ++j) {
    params[py::str(r.parameter_names[j])] = p[static_cast<Eigen::Index>(j)];
    sigma[py::str(r.parameter_names[j])] = r.sigma[static_cast<Eigen::Index>(j)];
  }
  out["parameters"] = params;
  out["sigma"] = sigma;
  out["estimated"] = r.estimated;
  out["covariance"] = r.covariance;
  out["correlation"] = r.correlation;
  out["reference"] = r.reference == ReferenceMode::kGiven ? "given" : "unknown";
  out["reference_nT"] = r.reference_nT;
  out["reference_sigma_nT"] = r.reference_sigma_nT;
  out["num_samples"] = r.num_samples;
  out["rmse_before_nT"] = r.rmse_before_nT;
  out["rmse_after_nT"] = r.rmse_after_nT;
  out["rmse_all_nT"] = r.rmse_all_nT;
  out["bic"] = r.bic;
  out["holdout_rmse_nT"] = r.holdout_rmse_nT;
  out["outliers"] = r.outliers;
  py::list diags;
  for (const Diagnostic& d : r.diagnostics) diags.append(DiagnosticDict(d));
  out["diagnostics"] = diags;
  return out;
}

}  // namespace

void BindEstimation(py::module_& m) {
  py::class_<Diagnostic>(m, "Diagnostic", "One finding about the data or the fit.")
      .def_property_readonly(
          "severity", [](const Diagnostic& d) { return std::string(ToString(d.severity)); },
          "'info', 'warning' or 'error'")
      .def_readonly("code", &Diagnostic::code, "stable code, e.g. 'coverage', 'outliers'")
      .def_readonly("message", &Diagnostic::message)
      .def_readonly("value", &Diagnostic::value, "the measured quantity")
      .def_readonly("threshold", &Diagnostic::threshold, "the threshold it was compared with")
      .def("to_dict", &DiagnosticDict)
      .def("__repr__", [](const Diagnostic& d) {
        return "<magcal.Diagnostic " + std::string(ToString(d.severity)) + " " + d.code + ">";
      });

  py::class_<FitResult>(m, "FitResult", R"doc(
The result of a fit at one model level. Parameters are in SensorModel.parameter_names order
(scale factors dimensionless, angles rad, biases nT in the sensor frame, S nT per channel unit).)doc")
      .def_property_readonly("level",
                             [](const FitResult& r) { return std::string(ToString(r.level)); })
      .def_readonly("model", &FitResult::model)
      .def_property_readonly(
          "parameters", [](const FitResult& r) { return r.model.Pack(); },
          "packed parameters (9 + 3K,)")
      .def_readonly("sigma", &FitResult::sigma, "1σ of each packed parameter (9 + 3K,)")
      .def_readonly("covariance", &FitResult::covariance, "(9 + 3K, 9 + 3K), zero if fixed")
      .def_readonly("correlation", &FitResult::correlation)
      .def_readonly("parameter_names", &FitResult::parameter_names)
      .def_readonly("channel_names", &FitResult::channel_names)
      .def_readonly("estimated", &FitResult::estimated)
      .def_property_readonly("reference",
                             [](const FitResult& r) {
                               return r.reference == ReferenceMode::kGiven ? "given" : "unknown";
                             })
      .def_readonly("reference_nT", &FitResult::reference_nT,
                    "estimated constant |B| (unknown reference), nT; else 0")
      .def_readonly("reference_sigma_nT", &FitResult::reference_sigma_nT)
      .def_readonly("num_samples", &FitResult::num_samples)
      .def_readonly("rmse_before_nT", &FitResult::rmse_before_nT)
      .def_readonly("rmse_after_nT", &FitResult::rmse_after_nT)
      .def_readonly("rmse_all_nT", &FitResult::rmse_all_nT)
      .def_readonly("bic", &FitResult::bic)
      .def_readonly("holdout_rmse_nT", &FitResult::holdout_rmse_nT)
      .def_readonly("outliers", &FitResult::outliers, "indices of outlier samples, sorted")
      .def_readonly("diagnostics", &FitResult::diagnostics)
      .def_property_readonly(
          "status", [](const FitResult& r) { return std::string(ToString(r.summary.status)); },
          "'converged', 'max-iterations', 'failed' or 'refused'")
      .def_property_readonly("message", [](const FitResult& r) { return r.summary.message; })
      .def_property_readonly("iterations", [](const FitResult& r) { return r.summary.iterations; })
      .def_property_readonly("time_s", [](const FitResult& r) { return r.summary.time_s; })
      .def_property_readonly("usable", [](const FitResult& r) { return r.summary.IsUsable(); })
      .def("has_errors", &FitResult::HasErrors)
      .def("brief_report", [](const FitResult& r) { return r.summary.BriefReport(); })
      .def("to_dict", &FitDict, "Every field as plain Python / numpy values.")
      .def("__repr__", [](const FitResult& r) {
        return "<magcal.FitResult " + std::string(ToString(r.level)) + " " +
               std::string(ToString(r.summary.status)) +
               " rmse_after_nT=" + std::to_string(r.rmse_after_nT) + ">";
      });

  m.def("_fit_options", &MakeOptions, py::arg("level"), py::arg("reference"), py::arg("loss"),
        py::arg("loss_scale_nT"), py::arg("outlier_threshold_sigma"), py::arg("max_iterations"),
        py::arg("function_tolerance"), py::arg("parameter_tolerance"), py::arg("threads"),
        py::arg("start_from_identity"));
  py::class_<FitOptions>(m, "FitOptions");

  m.def(
      "calibrate_dataset",
      [](const Dataset& data, const std::string& level, const FitOptions& options) -> py::object {
        if (level == "all") {
          std::vector<FitResult> out;
          {
            py::gil_scoped_release release;
            out = CompareModelLevels(data, options);
          }
          return py::cast(std::move(out));
        }
        FitResult r;
        {
          py::gil_scoped_release release;
          r = Calibrate(data, options);
        }
        return py::cast(std::move(r));
      },
      py::arg("data"), py::arg("level"), py::arg("options"),
      "Calibrate() (or CompareModelLevels() for level 'all') on a Dataset; the GIL is released.");

  m.def(
      "magnitude_residuals",
      [](const SensorModel& model, const Dataset& data, double constant_reference_nT) {
        py::gil_scoped_release release;
        return MagnitudeResiduals(model, data, constant_reference_nT);
      },
      py::arg("model"), py::arg("data"), py::arg("constant_reference_nT") = 0.0,
      "|model.Correct(raw_i, u_i)| − R_i (nT) per sample.");
  m.def("angular_accuracy_deg", &AngularAccuracyDeg, py::arg("rmse_nT"), py::arg("field_nT"));
}

}  // namespace magcal::python
