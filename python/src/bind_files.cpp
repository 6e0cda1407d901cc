// Bindings of the application layer: the calibration file, its summary, reference magnitudes.
#include "bindings.h"
#include "magcal/estimation/model_selection.h"
#include "magcal/workflow/calibrate/calibration_summary.h"
#include "magcal/workflow/dataset/dataset_reader.h"
#include "magcal/workflow/dataset/reference_model.h"
#include "magcal/workflow/file/calibration_json.h"
#include "progress.h"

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
      .def_property(
          "field_unit",
          [](const wf::CalibrationMetadata& m) { return std::string(io::ToString(m.field_unit)); },
          [](wf::CalibrationMetadata& m, const std::string& s) {
            m.field_unit = io::ParseFieldUnit(s, "field_unit");
          },
          "unit of the field columns as read: nT, uT, mG, G or counts")
      .def_readwrite("field_scale_to_nT", &wf::CalibrationMetadata::field_scale_to_nT)
      .def_property(
          "reference_source",
          [](const wf::CalibrationMetadata& m) {
            return std::string(wf::ToString(m.reference_source));
          },
          [](wf::CalibrationMetadata& m, const std::string& s) {
            m.reference_source = wf::ParseReferenceSource(s, "reference_source");
          },
          "none, column, constant, unknown-constant, model or simulated")
      .def_readwrite("reference_detail", &wf::CalibrationMetadata::reference_detail)
      .def_readwrite("reference_constant_nT", &wf::CalibrationMetadata::reference_constant_nT);

  py::class_<wf::CalibrationFile>(
      m, "CalibrationFile", "A calibration file: metadata, every fitted level, the chosen one.")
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
      "load_dataset",
      [](const std::string& path, const std::vector<std::string>& field_columns,
         const std::string& units, double counts_scale_nT, bool check_units,
         const std::string& time_column, const std::vector<std::string>& aux_columns,
         const std::string& telemetry_file, const std::string& telemetry_time_column,
         double max_gap_s, const std::string& reference, const std::string& ref_column,
         double ref_constant_nT, const std::string& ref_model, const std::string& tle_file,
         const std::vector<std::string>& position_columns, bool compute_checksum,
         const py::object& progress) {
        wf::DatasetOptions o;
        o.field_columns = field_columns;
        o.units = units;
        o.counts_scale_nT = counts_scale_nT;
        o.check_units = check_units;
        o.time_column = time_column;
        o.aux_columns = aux_columns;
        o.telemetry_file = telemetry_file;
        o.telemetry_time_column = telemetry_time_column;
        o.max_gap_s = max_gap_s;
        if (reference == "none") {
          o.reference = wf::ReferenceSource::kNone;
        } else if (reference == "column") {
          o.reference = wf::ReferenceSource::kColumn;
        } else if (reference == "constant") {
          o.reference = wf::ReferenceSource::kConstant;
        } else if (reference == "unknown") {
          o.reference = wf::ReferenceSource::kUnknownConstant;
        } else if (reference == "model") {
          o.reference = wf::ReferenceSource::kModel;
        } else {
          throw InputError("unknown reference source '" + reference +
                           "' (expected none, column, constant, unknown or model)");
        }
        o.ref_column = ref_column;
        o.ref_constant_nT = ref_constant_nT;
        o.ref_model = ref_model;
        o.tle_file = tle_file;
        o.position_columns = position_columns;
        o.compute_checksum = compute_checksum;
        std::string why;
        if (!o.IsValid(&why)) throw InputError("dataset options: " + why);
        PythonProgress report(progress);
        o.progress = report.Callback();
        wf::LoadedDataset loaded;
        {
          py::gil_scoped_release release;
          loaded = wf::LoadDataset(path, o);
        }
        report.Rethrow();
        return py::make_tuple(std::move(loaded.data), std::move(loaded.meta),
                              std::move(loaded.warnings));
      },
      py::arg("path"), py::arg("field_columns"), py::arg("units"), py::arg("counts_scale_nT"),
      py::arg("check_units"), py::arg("time_column"), py::arg("aux_columns"),
      py::arg("telemetry_file"), py::arg("telemetry_time_column"), py::arg("max_gap_s"),
      py::arg("reference"), py::arg("ref_column"), py::arg("ref_constant_nT"), py::arg("ref_model"),
      py::arg("tle_file"), py::arg("position_columns"), py::arg("compute_checksum"),
      py::arg("progress") = py::none(),
      "The CLI's data reader (LoadDataset): (Dataset, CalibrationMetadata, warnings).");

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
