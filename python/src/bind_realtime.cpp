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

  m.def(
      "export_calibration",
      [](const SensorModel& model, const std::vector<std::string>& channel_names,
         const std::string& format, const std::string& symbol_prefix, int instance,
         const std::string& compensation_channel, const std::string& compensation_type,
         int px4_battery_instance, const std::string& source,
         const std::vector<std::string>& channel_units) {
        ExportOptions o;
        o.channel_units = channel_units;
        o.symbol_prefix = symbol_prefix;
        o.instance = instance;
        o.compensation_channel = compensation_channel;
        o.compensation_type = ParseCompensationType(compensation_type);
        o.px4_battery_instance = px4_battery_instance;
        o.source = source;
        return ExportCalibration(model, channel_names, ParseExportFormat(format), o);
      },
      py::arg("model"), py::arg("channel_names"), py::arg("format"),
      py::arg("symbol_prefix") = "magcal_cal", py::arg("instance") = 0,
      py::arg("compensation_channel") = "", py::arg("compensation_type") = "current",
      py::arg("px4_battery_instance") = 0, py::arg("source") = "",
      py::arg("channel_units") = std::vector<std::string>{},
      "The text of a calibration for flight software: format 'json', 'c-header', 'px4' or "
      "'ardupilot' (units converted as each expects).");
}

}  // namespace magcal::python
