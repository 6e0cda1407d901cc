// Bindings of the field module: IGRF/WMM (or a coefficient file) on arrays.
#include "bindings.h"
#include "magcal/field/magnetic_model.h"

namespace magcal::python {

void BindField(py::module_& m) {
  using field::MagneticModel;
  py::class_<MagneticModel>(m, "MagneticModel", R"doc(
A geomagnetic main-field model: "igrf14" ("igrf"), "wmm2025" ("wmm"), or an official coefficient
file (IGRF text, SHC, WMM .COF). Geocentric synthesis, reference radius 6371.2 km; geodetic
positions on WGS84.)doc")
      .def(py::init([](const std::string& name_or_path) {
             return MagneticModel::BuiltinOrFile(name_or_path);
           }),
           py::arg("name_or_path") = "igrf14")
      .def_property_readonly("name", &MagneticModel::name)
      .def_property_readonly("valid_from_year", &MagneticModel::valid_from_year)
      .def_property_readonly("valid_to_year", &MagneticModel::valid_to_year)
      .def_property_readonly("max_degree", &MagneticModel::max_degree)
      .def("is_valid_at", &MagneticModel::IsValidAt, py::arg("decimal_year"))
      .def(
          "field_ecef",
          [](const MagneticModel& model, const Array& decimal_year, const Array& r_ecef_km) {
            const auto y = Vec(decimal_year, "decimal_year");
            const auto r = Rows3(r_ecef_km, "r_ecef_km");
            if (y.size() != r.cols())
              throw InputError("decimal_year and r_ecef_km differ in length");
            py::array_t<double> out = NewRows3(r.cols());
            auto b = Rows3Mut(out);
            {
              py::gil_scoped_release release;
              model.FieldEcefInto(y, r, b);
            }
            return out;
          },
          py::arg("decimal_year"), py::arg("r_ecef_km"),
          "B in ECEF (N, 3) (nT) at ECEF positions (N, 3) (km) and decimal years (N,); GIL "
          "released.")
      .def(
          "field_ned",
          [](const MagneticModel& model, const Array& decimal_year, const Array& lat_rad,
             const Array& lon_rad, const Array& height_km) {
            const auto y = Vec(decimal_year, "decimal_year");
            const auto la = Vec(lat_rad, "lat_rad"), lo = Vec(lon_rad, "lon_rad");
            const auto h = Vec(height_km, "height_km");
            if (la.size() != y.size() || lo.size() != y.size() || h.size() != y.size()) {
              throw InputError("decimal_year, latitude, longitude and height differ in length");
            }
            py::array_t<double> out = NewRows3(y.size());
            auto b = Rows3Mut(out);
            {
              py::gil_scoped_release release;
              model.FieldNedInto(y, la, lo, h, b);
            }
            return out;
          },
          py::arg("decimal_year"), py::arg("lat_rad"), py::arg("lon_rad"), py::arg("height_km"),
          "B (N, 3) (nT) in the local geodetic north-east-down frame at WGS84 geodetic points "
          "(latitude, longitude rad; height above the ellipsoid km); GIL released.");
}

}  // namespace magcal::python
