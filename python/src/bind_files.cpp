// Bindings of the application layer: the calibration file, its summary, reference magnitudes.
#include "bindings.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/workflow/calibration_json.h"
#include "magcal/workflow/calibration_summary.h"
#include "magcal/workflow/reference_model.h"

namespace magcal::python {

namespace wf = magcal::workflow;

void BindFiles(py::module_& m) {
  py::class_<wf::CalibrationMetadata>(m, "CalibrationMetadata",
                                      "Where the fitted data came from (docs/json-schema.md).")
      .def(py::init<>())
      .def_readwrite("kind", &wf::CalibrationMetadata::kind)
      .def_readwrite("magcal_version", &wf::CalibrationMetadata::magcal_version)
      .def_readwrite("created_utc", &wf::CalibrationMetadata::created_utc)
      .def_readwrite("input_file", &wf::CalibrationMetadata::input_file)
      .def_readwrite("input_sha256", &wf::CalibrationMetadata::input_sha256)
      .def_readwrite("channel_names", &wf::CalibrationMetadata::channel_names)
      .def_readwrite("channel_units", &wf::CalibrationMetadata::channel_units)
      .def_readwrite("field_columns", &wf::CalibrationMetadata::field_columns)
      .def_readwrite("field_unit", &wf::CalibrationMetadata::field_unit)
      .def_readwrite("field_scale_to_nT", &wf::CalibrationMetadata::field_scale_to_nT)
      .def_readwrite("reference_source", &wf::CalibrationMetadata::reference_source)
      .def_readwrite("reference_detail", &wf::CalibrationMetadata::reference_detail)
      .def_readwrite("reference_constant_nT", &wf::CalibrationMetadata::reference_constant_nT);

  py::class_<wf::CalibrationFile>(m, "CalibrationFile",
                                  "A calibration file: metadata, every fitted level, the chosen one.")
      .def_readwrite("meta", &wf::CalibrationFile::meta)
      .def_readwrite("levels", &wf::CalibrationFile::levels)
      .def_readwrite("selected", &wf::CalibrationFile::selected)
      .def("selected_level", &wf::CalibrationFile::Selected, py::return_value_policy::copy)
      .def("to_json", &wf::CalibrationToJsonText, "The file's JSON text.");

  m.def("make_calibration_file", &wf::MakeCalibrationFile, py::arg("meta"), py::arg("levels"),
        py::arg("selected") = -1);
  m.def("select_best_level", &SelectBestLevel, py::arg("levels"),
        "Index of the recommended level (lowest BIC among the usable fits), -1 if none.");
  m.def("calibration_from_json", &wf::CalibrationFromJsonText, py::arg("text"),
        py::arg("source") = "<string>");
  m.def("read_calibration_json", &wf::ReadCalibrationJson, py::arg("path"));
  m.def("write_calibration_json", &wf::WriteCalibrationJson, py::arg("file"), py::arg("path"),
        "Writes atomically (a temporary beside the file, renamed on success).");
  m.def("format_calibration_summary", &wf::FormatCalibrationSummary, py::arg("file"),
        "The summary `magcal calibrate` prints.");

  m.def(
      "reference_magnitudes",
      [](const std::string& model, const std::string& tle_file, const std::optional<Array>& pos,
         const std::string& frame, const Array& unix_s) {
        const auto t = Vec(unix_s, "times");
        Eigen::Matrix3Xd values(3, t.size());
        wf::PositionColumns cols;
        if (pos) {
          values = Rows3(*pos, "positions");
          if (values.cols() != t.size()) throw InputError("positions and times differ in length");
        } else {
          values.setZero();
        }
        if (frame == "geodetic") {
          cols.kind = wf::PositionColumns::Kind::kGeodetic;
          cols.names = {"lat_deg", "lon_deg", "alt_km"};
        } else if (frame == "ecef") {
          cols.kind = wf::PositionColumns::Kind::kEcef;
          cols.names = {"ecef_x_km", "ecef_y_km", "ecef_z_km"};
        } else {
          throw InputError("unknown position frame '" + frame + "' (expected geodetic or ecef)");
        }
        cols.index = {0, 1, 2};
        cols.angle_unit_explicit = true;  // the arrays are in degrees and km, as documented
        py::gil_scoped_release release;
        wf::TleOptions tle;
        tle.file = tle_file;
        // Implausible positions are refused as for a CSV; a stale TLE is refused beyond 14 days.
        const Eigen::Matrix3Xd checked =
            pos ? wf::CheckedPositions(cols, values, t, "<array>") : values;
        std::vector<std::string> warnings;
        return wf::ReferenceMagnitudes(model, tle, cols.kind, checked, t, "<array>", &warnings);
      },
      py::arg("model"), py::arg("tle_file"), py::arg("positions"), py::arg("frame"),
      py::arg("unix_s"),
      "|B| (nT) of a field model at each sample: positions (N, 3) geodetic (lat deg, lon deg, "
      "height km) or ECEF (km), or SGP4 positions from a TLE file; GIL released.");
}

}  // namespace magcal::python
