// Bindings of the core module: SensorModel, Dataset, UTC time conversions.
#include "bindings.h"
#include "magcal/core/dataset.h"
#include "magcal/core/progress.h"
#include "magcal/core/sensor_model.h"
#include "magcal/core/time.h"

namespace magcal::python {

namespace {

Dataset MakeDataset(const Array& raw, const std::optional<Array>& aux,
                    std::vector<std::string> aux_names, const std::optional<Array>& ref,
                    const std::optional<Array>& time, std::string source) {
  Dataset d;
  d.raw_nT = Rows3(raw, "raw_nT");
  const Eigen::Index n = d.size();
  if (aux) {
    d.aux = RowsK(*aux, "channels");
    if (d.aux.cols() != n) {
      throw InputError("channels has " + std::to_string(d.aux.cols()) + " rows but raw_nT has " +
                       std::to_string(n));
    }
  } else {
    d.aux.resize(0, n);
  }
  if (aux_names.empty()) {
    for (int c = 0; c < d.num_channels(); ++c) aux_names.push_back("u" + std::to_string(c));
  }
  if (static_cast<int>(aux_names.size()) != d.num_channels()) {
    throw InputError(std::to_string(aux_names.size()) + " channel names for " +
                     std::to_string(d.num_channels()) + " channels");
  }
  d.aux_names = std::move(aux_names);
  if (ref) {
    d.ref_nT = Vec(*ref, "reference_nT");
    if (d.ref_nT.size() != n) {
      throw InputError("reference_nT has " + std::to_string(d.ref_nT.size()) +
                       " values but raw_nT has " + std::to_string(n) + " rows");
    }
  }
  if (time) d.time_s = Vec(*time, "time_s");
  d.source = std::move(source);
  d.Validate();
  return d;
}

}  // namespace

void BindCore(py::module_& m) {
  py::class_<SensorModel>(m, "SensorModel", R"doc(
The sensor error model raw = T·B + bias + S·u (sensor frame, nT).

T is lower-triangular from the scale factors a, b, c (dimensionless) and the non-orthogonality
angles rho (y towards x), phi (z towards y), lambda (z towards x) (rad); bias_nT (3,) is the
hard-iron bias (nT); s_nT_per_unit (3, K) is the bias per unit of each telemetry channel
(nT per channel unit). The correction is B = A·(raw − bias − S·u), A = T⁻¹.)doc")
      .def(py::init([](int k) { return SensorModel::Identity(k); }), py::arg("num_channels") = 0,
           "The identity model (perfect sensor) with K channels.")
      .def_readwrite("a", &SensorModel::a, "x-axis scale factor (dimensionless)")
      .def_readwrite("b", &SensorModel::b, "y-axis scale factor (dimensionless)")
      .def_readwrite("c", &SensorModel::c, "z-axis scale factor (dimensionless)")
      .def_readwrite("rho", &SensorModel::rho, "non-orthogonality of y towards x (rad)")
      .def_readwrite("phi", &SensorModel::phi, "non-orthogonality of z towards y (rad)")
      .def_readwrite("lambda_", &SensorModel::lambda, "non-orthogonality of z towards x (rad)")
      .def_readwrite("bias_nT", &SensorModel::bias_nT, "hard-iron bias (3,), sensor frame (nT)")
      .def_readwrite("s_nT_per_unit", &SensorModel::s_nT_per_unit,
                     "bias per channel unit (3, K) (nT per unit)")
      .def_property_readonly("num_channels", &SensorModel::num_channels)
      .def("pack", &SensorModel::Pack, "The 9 + 3K parameters (parameter_names order).")
      .def_static(
          "unpack", [](const Eigen::VectorXd& p) { return SensorModel::Unpack(p); },
          py::arg("parameters"), "Inverse of pack().")
      .def_static("parameter_names", &SensorModel::ParameterNames, py::arg("channel_names"),
                  "Names of the 9 + 3K packed parameters, with their units.")
      .def("scale_skew", &SensorModel::ScaleSkew, "T (3, 3), dimensionless.")
      .def("correction_matrix", &SensorModel::Correction, "A = T⁻¹ (3, 3), lower-triangular.")
      .def("is_valid", [](const SensorModel& s) { return s.IsValid(); })
      .def(
          "correct",
          [](const SensorModel& s, const Array& raw_nT, const std::optional<Array>& channels) {
            const auto raw = Rows3(raw_nT, "raw_nT");
            const Eigen::Index n = raw.cols();
            const int k = s.num_channels();
            const double* u = nullptr;
            if (k > 0) {
              if (!channels) {
                throw InputError("the model has " + std::to_string(k) +
                                 " telemetry channels: give channels (N, " + std::to_string(k) +
                                 ")");
              }
              const auto ch = RowsK(*channels, "channels");
              if (ch.rows() != k || ch.cols() != n) {
                throw InputError("channels must be (" + std::to_string(n) + ", " +
                                 std::to_string(k) + ")");
              }
              u = ch.data();
            }
            py::array_t<double> out = NewRows3(n);
            auto o = Rows3Mut(out);
            {
              py::gil_scoped_release release;
              for (Eigen::Index i = 0; i < n; ++i) {
                o.col(i) = s.Correct(raw.col(i),
                                     Eigen::Map<const Eigen::VectorXd>(
                                         u ? u + static_cast<Eigen::Index>(k) * i : nullptr, k));
              }
            }
            return out;
          },
          py::arg("raw_nT"), py::arg("channels") = py::none(),
          "B = A·(raw − bias − S·u) (N, 3) (nT, sensor frame) for any K (SensorModel::Correct); "
          "magcal.correct uses the Corrector when K ≤ 16 (the C API's limit).")
      .def("__repr__",
           [](const SensorModel& s) {
             return "<magcal.SensorModel K=" + std::to_string(s.num_channels()) + ">";
           })
      .def(py::pickle([](const SensorModel& s) { return s.Pack(); },
                      [](const Eigen::VectorXd& p) { return SensorModel::Unpack(p); }));

  py::class_<Progress>(m, "Progress", R"doc(
One progress report of long work, given to a `progress` callback (load_dataset, calibrate):
phase ("reading data.csv", "fitting, level full"), done and total (0: not known ahead) in
unit ("bytes", "samples" or "iterations"), finished (the last report of the phase).)doc")
      .def_readonly("phase", &Progress::phase)
      .def_readonly("done", &Progress::done)
      .def_readonly("total", &Progress::total)
      .def_property_readonly("unit", [](const Progress& p) { return std::string(p.unit); })
      .def_readonly("finished", &Progress::finished)
      .def("__repr__", [](const Progress& p) {
        return "Progress(phase='" + p.phase + "', done=" + std::to_string(p.done) +
               ", total=" + std::to_string(p.total) + ", unit='" + p.unit +
               "', finished=" + (p.finished ? "True" : "False") + ")";
      });

  py::class_<Dataset>(m, "Dataset", R"doc(
Calibration samples (copied into the library's layout): raw_nT (N, 3) in the sensor frame (nT),
channels (N, K) in their own units, reference_nT (N,) the reference |B| (nT, optional),
time_s (N,) Unix UTC seconds (optional).)doc")
      .def(py::init(&MakeDataset), py::arg("raw_nT"), py::arg("channels") = py::none(),
           py::arg("channel_names") = std::vector<std::string>{},
           py::arg("reference_nT") = py::none(), py::arg("time_s") = py::none(),
           py::arg("source") = "<array>")
      .def_property_readonly("size", &Dataset::size)
      .def("__len__", &Dataset::size)
      .def_property_readonly("num_channels", &Dataset::num_channels)
      .def_property_readonly("has_reference", &Dataset::has_reference,
                             "True if the data set has a per-sample reference magnitude")
      .def_readonly("channel_names", &Dataset::aux_names)
      .def_readonly("source", &Dataset::source)
      .def_property_readonly("raw_nT", [](const Dataset& d) { return ToRows(d.raw_nT); })
      .def_property_readonly("channels", [](const Dataset& d) { return ToRows(d.aux); })
      .def_property_readonly("reference_nT",
                             [](const Dataset& d) -> py::object {
                               if (!d.has_reference()) return py::none();
                               return py::cast(Eigen::VectorXd(d.ref_nT));
                             })
      .def_property_readonly("time_s",
                             [](const Dataset& d) -> py::object {
                               if (d.time_s.size() == 0) return py::none();
                               return py::cast(Eigen::VectorXd(d.time_s));
                             })
      .def("slice", &Dataset::Slice, py::arg("begin"), py::arg("count"))
      .def(py::pickle(
          [](const Dataset& d) {
            return py::make_tuple(ToRows(d.raw_nT), ToRows(d.aux), d.aux_names,
                                  Eigen::VectorXd(d.ref_nT), Eigen::VectorXd(d.time_s), d.source);
          },
          [](const py::tuple& t) {
            Dataset d;
            const Array raw = t[0].cast<Array>(), aux = t[1].cast<Array>();
            d.raw_nT = Rows3(raw, "raw_nT");
            d.aux = RowsK(aux, "channels");
            d.aux.resize(d.aux.rows(), d.raw_nT.cols());
            d.aux_names = t[2].cast<std::vector<std::string>>();
            d.ref_nT = t[3].cast<Eigen::VectorXd>();
            d.time_s = t[4].cast<Eigen::VectorXd>();
            d.source = t[5].cast<std::string>();
            return d;
          }));

  m.def("parse_iso8601_utc", &ParseIso8601Utc, py::arg("text"), py::arg("context") = "",
        "ISO 8601 UTC instant -> Unix seconds.");
  m.def("format_iso8601_utc", &FormatIso8601Utc, py::arg("unix_s"), py::arg("decimals") = 3);
  m.def(
      "decimal_year",
      [](const Array& unix_s) {
        const auto t = Vec(unix_s, "unix_s");
        Eigen::VectorXd y(t.size());
        for (Eigen::Index i = 0; i < t.size(); ++i) y[i] = DecimalYearFromUnix(t[i]);
        return y;
      },
      py::arg("unix_s"), "Decimal years (as geomagnetic models use them) of Unix UTC seconds.");
}

}  // namespace magcal::python
