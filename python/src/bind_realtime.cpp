// Bindings of the real-time module: the Corrector on arrays, and the exports.
#include "bindings.h"
#include "magcal/realtime/corrector.h"
#include "magcal/realtime/export.h"

namespace magcal::python {

void BindRealtime(py::module_& m) {
  py::class_<Corrector>(m, "Corrector", R"doc(
Applies a SensorModel: B = A·(raw − bias − S·u) (sensor frame, nT), with the arithmetic of the
C API (the same bits flight code computes).)doc")
      .def(py::init<const SensorModel&, std::vector<std::string>>(), py::arg("model"),
           py::arg("channel_names") = std::vector<std::string>{})
      .def_property_readonly("num_channels", &Corrector::num_channels)
      .def_property_readonly("channel_names", &Corrector::channel_names)
      .def_property_readonly("model", &Corrector::model)
      .def("correction_matrix", &Corrector::correction_matrix)
      .def(
          "correct",
          [](const Corrector& c, const Array& raw_nT, const std::optional<Array>& channels) {
            const auto raw = Rows3(raw_nT, "raw_nT");
            const Eigen::Index n = raw.cols();
            const int k = c.num_channels();
            const double* u = nullptr;
            if (k > 0) {
              if (!channels) {
                throw InputError("the calibration has " + std::to_string(k) +
                                 " telemetry channels: give channels (N, " + std::to_string(k) +
                                 ")");
              }
              const auto ch = RowsK(*channels, "channels");
              if (ch.rows() != k || ch.cols() != n) {
                throw InputError("channels must be (" + std::to_string(n) + ", " +
                                 std::to_string(k) + "), got (" + std::to_string(ch.cols()) + ", " +
                                 std::to_string(ch.rows()) + ")");
              }
              u = ch.data();
            }
            py::array_t<double> out = NewRows3(n);
            double* o = out.mutable_data();
            {
              py::gil_scoped_release release;
              for (Eigen::Index i = 0; i < n; ++i) {
                c.Correct(raw.data() + 3 * i, u ? u + static_cast<Eigen::Index>(k) * i : nullptr,
                          o + 3 * i);
              }
            }
            return out;
          },
          py::arg("raw_nT"), py::arg("channels") = py::none(),
          "Corrected field (N, 3) (nT, sensor frame) from raw (N, 3) (nT) and channels (N, K); "
          "the inputs are read in place (no copy for C-contiguous float64); GIL released.");
}

}  // namespace magcal::python
