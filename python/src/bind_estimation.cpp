// Bindings of the estimation module: options, fit results, calibrate.
#include <limits>
#include <optional>
#include <utility>

#include "array_view.h"
#include "bindings.h"
#include "magcal/core/dataset.h"
#include "magcal/estimation/calibrate.h"
#include "magcal/estimation/model_selection.h"
#include "progress.h"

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

/// `base` with the staged-calibration and model-term options (FitOptions in calibrate.h).
FitOptions WithStaging(const FitOptions& base, const std::optional<SensorModel>& prior,
                       const std::string& hold,
                       const std::vector<std::pair<std::string, std::optional<double>>>& fixed,
                       bool estimate_time_shift, double time_shift_max_s,
                       int time_shift_grid_points, const std::string& temperature_channel,
                       bool estimate_temperature_scale, double temperature_reference_degC,
                       bool estimate_bias_drift, double bias_drift_reference_time_s) {
  FitOptions o = base;
  o.prior = prior;
  o.hold = ParseParameterGroups(hold);
  o.fixed.clear();
  for (const auto& [name, value] : fixed) o.fixed.push_back(FixedParameter{name, value});
  o.estimate_time_shift = estimate_time_shift;
  o.time_shift_max_s = time_shift_max_s;
  o.time_shift_grid_points = time_shift_grid_points;
  o.temperature_channel = temperature_channel;
  o.estimate_temperature_scale = estimate_temperature_scale;
  o.temperature_reference_degC = temperature_reference_degC;
  o.estimate_bias_drift = estimate_bias_drift;
  o.bias_drift_reference_time_s = bias_drift_reference_time_s;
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
  out["time_shift_s"] = r.time_shift_s;
  out["time_shift_sigma_s"] = r.time_shift_sigma_s;
  out["time_shift_profile_s"] = r.time_shift_profile_s;
  out["time_shift_profile_rmse_nT"] = r.time_shift_profile_rmse_nT;
  out["temperature_channel"] = r.temperature_channel;
  out["temperature_scale_per_degC"] = r.temperature_scale_per_degC;
  out["temperature_scale_sigma_per_degC"] = r.temperature_scale_sigma_per_degC;
  out["temperature_reference_degC"] = r.temperature_reference_degC;
  out["has_bias_drift"] = r.has_bias_drift;
  out["bias_drift_nT_per_day"] = r.bias_drift_nT_per_day;
  out["bias_drift_sigma_nT_per_day"] = r.bias_drift_sigma_nT_per_day;
  out["bias_drift_reference_time_s"] = r.bias_drift_reference_time_s;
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
      .def_readonly(
          "noise_variance_nT2", &FitResult::noise_variance_nT2,
          "σ² (nT², per axis) the reference was corrected with for the noise bias; 0: none")
      .def_readonly("holdout_rmse_nT", &FitResult::holdout_rmse_nT)
      .def_readonly("outliers", &FitResult::outliers, "indices of outlier samples, sorted")
      .def_readonly("time_shift_s", &FitResult::time_shift_s,
                    "time shift τ (s) of the channels, u(t − τ); 0 without the term")
      .def_readonly("time_shift_sigma_s", &FitResult::time_shift_sigma_s, "1σ of τ (s)")
      .def_readonly("time_shift_profile_s", &FitResult::time_shift_profile_s,
                    "the start's τ grid (s)")
      .def_readonly("time_shift_profile_rmse_nT", &FitResult::time_shift_profile_rmse_nT,
                    "RMS magnitude residual (nT) of the closed-form solve at each grid τ")
      .def_readonly("temperature_channel", &FitResult::temperature_channel)
      .def_readonly("temperature_scale_per_degC", &FitResult::temperature_scale_per_degC,
                    "k (3,) per sensor axis (1/°C): a(θ) = a·(1 + k_x(θ − θ₀)), likewise b, c")
      .def_readonly("temperature_scale_sigma_per_degC",
                    &FitResult::temperature_scale_sigma_per_degC, "1σ of k (1/°C)")
      .def_readonly("temperature_reference_degC", &FitResult::temperature_reference_degC, "θ₀ (°C)")
      .def_readonly("has_bias_drift", &FitResult::has_bias_drift)
      .def_readonly("bias_drift_nT_per_day", &FitResult::bias_drift_nT_per_day,
                    "ḃ (3,) nT/day, sensor frame: bias(t) = bias + ḃ·(t − t₀)/86400")
      .def_readonly("bias_drift_sigma_nT_per_day", &FitResult::bias_drift_sigma_nT_per_day,
                    "1σ of ḃ (nT/day)")
      .def_readonly("bias_drift_reference_time_s", &FitResult::bias_drift_reference_time_s,
                    "t₀ (s, the data's time base)")
      .def_readonly("alignment", &FitResult::alignment,
                    "the alignment rotation (vector fit only; else estimated False)")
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
  using F = FitOptions;
  py::class_<F>(m, "FitOptions",
                "Options of a fit (FitOptions in calibrate.h), every field read/write with the "
                "library's defaults.")
      .def(py::init<>())
      .def_property(
          "level", [](const F& o) { return std::string(ToString(o.level)); },
          [](F& o, const std::string& s) { o.level = ParseModelLevel(s); },
          "bias, bias-scale, constant or full (full)")
      .def_property(
          "reference",
          [](const F& o) { return o.reference == ReferenceMode::kGiven ? "given" : "unknown"; },
          [](F& o, const std::string& s) {
            if (s != "given" && s != "unknown") {
              throw InputError("reference '" + s + "': expected given or unknown");
            }
            o.reference = s == "given" ? ReferenceMode::kGiven : ReferenceMode::kUnknownConstant;
          },
          "given (a reference magnitude per sample) or unknown (constant, estimated)")
      .def_property(
          "loss", [](const F& o) { return std::string(ToString(o.loss)); },
          [](F& o, const std::string& s) { o.loss = ParseLossFunction(s); },
          "squared (default), huber or cauchy")
      .def_readwrite("loss_scale_nT", &F::loss_scale_nT, "robust loss scale, nT (0: 2.5 robust σ)")
      .def_readwrite("outlier_threshold_sigma", &F::outlier_threshold_sigma, "(5)")
      .def_readwrite("max_iterations", &F::max_iterations, "(50)")
      .def_readwrite("function_tolerance", &F::function_tolerance, "(1e-12)")
      .def_readwrite("parameter_tolerance", &F::parameter_tolerance, "(1e-10)")
      .def_readwrite("num_threads", &F::num_threads, "threads of the sums (1; the job: 0 = all)")
      .def_readwrite("start_from_identity", &F::start_from_identity, "(False)")
      .def_readwrite("prior", &F::prior, "SensorModel of the held parameters (None)")
      .def_property(
          "hold", [](const F& o) { return ToString(o.hold); },
          [](F& o, const std::string& s) { o.hold = ParseParameterGroups(s); },
          "groups held at the prior: comma list of scale, angles, shape, bias, channels")
      .def_readwrite("estimate_time_shift", &F::estimate_time_shift, "(False)")
      .def_readwrite("time_shift_max_s", &F::time_shift_max_s, "bound of |τ|, s (2)")
      .def_readwrite("time_shift_grid_points", &F::time_shift_grid_points, "(41)")
      .def_readwrite("temperature_channel", &F::temperature_channel, "channel in °C ('')")
      .def_readwrite("estimate_temperature_scale", &F::estimate_temperature_scale, "(False)")
      .def_readwrite("temperature_reference_degC", &F::temperature_reference_degC,
                     "θ₀, °C (NaN: the channel's mean)")
      .def_readwrite("estimate_bias_drift", &F::estimate_bias_drift, "(False)")
      .def_readwrite("bias_drift_reference_time_s", &F::bias_drift_reference_time_s,
                     "t₀, s (NaN: the mean sample time)")
      .def_readwrite("noise_variance_nT2", &F::noise_variance_nT2,
                     "σ² per axis (nT²): a given R is read as R + σ²/R (0: as given)")
      .def("is_valid", [](const F& o) {
        std::string why;
        const bool ok = o.IsValid(&why);
        return py::make_tuple(ok, why);
      });
  m.def("_with_staging", &WithStaging, py::arg("options"), py::arg("prior"), py::arg("hold"),
        py::arg("fixed"), py::arg("estimate_time_shift"), py::arg("time_shift_max_s"),
        py::arg("time_shift_grid_points"), py::arg("temperature_channel"),
        py::arg("estimate_temperature_scale"), py::arg("temperature_reference_degC"),
        py::arg("estimate_bias_drift") = false,
        py::arg("bias_drift_reference_time_s") = std::numeric_limits<double>::quiet_NaN());
  m.def(
      "align_prior_channels",
      [](const SensorModel& prior, const std::vector<std::string>& prior_channels,
         const std::vector<std::string>& data_channels) {
        std::vector<std::string> dropped;
        SensorModel aligned = AlignPriorChannels(prior, prior_channels, data_channels, &dropped);
        return py::make_tuple(aligned, dropped);
      },
      py::arg("prior"), py::arg("prior_channels"), py::arg("data_channels"),
      "(prior with its S columns in the data's channel order, the prior channels dropped): a "
      "data channel the prior lacks gets S = 0.");

  m.def(
      "_array_layout",
      [](const py::object& raw_nT, const py::object& channels, const py::object& reference_nT,
         const py::object& time_s) {
        return ArrayDataset(raw_nT, channels, {}, reference_nT, time_s, "<array>").Layout();
      },
      py::arg("raw_nT"), py::arg("channels") = py::none(), py::arg("reference_nT") = py::none(),
      py::arg("time_s") = py::none(),
      "For each input, 'view' (read in place by calibrate_arrays), 'copy' (converted) or "
      "'none'.");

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
