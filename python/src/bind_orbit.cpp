// Bindings of the orbit module: TLE parsing, SGP4 on arrays of times, TEME -> ECEF.
#include "bindings.h"
#include "magcal/core/time.h"
#include "magcal/orbit/frames.h"
#include "magcal/orbit/sgp4.h"
#include "magcal/orbit/tle.h"
#include "magcal/orbit/track.h"

namespace magcal::python {

void BindOrbit(py::module_& m) {
  using orbit::Sgp4;
  using orbit::Tle;
  py::class_<Tle>(m, "Tle", "A NORAD two-line element set (angles rad, mean motion rev/day).")
      .def_static(
          "parse",
          [](const std::string& l1, const std::string& l2, const std::string& name,
             bool verify_checksum) {
            orbit::TleParseOptions o;
            o.verify_checksum = verify_checksum;
            return Tle::Parse(l1, l2, name, o);
          },
          py::arg("line1"), py::arg("line2"), py::arg("name") = "",
          py::arg("verify_checksum") = true)
      .def_readonly("name", &Tle::name)
      .def_readonly("line1", &Tle::line1)
      .def_readonly("line2", &Tle::line2)
      .def_readonly("satellite_number", &Tle::satellite_number)
      .def_readonly("epoch_unix_s", &Tle::epoch_unix_s)
      .def_readonly("epoch_year", &Tle::epoch_year)
      .def_readonly("epoch_day_of_year", &Tle::epoch_day_of_year)
      .def_readonly("inclination_rad", &Tle::inclination_rad)
      .def_readonly("raan_rad", &Tle::raan_rad)
      .def_readonly("eccentricity", &Tle::eccentricity)
      .def_readonly("arg_perigee_rad", &Tle::arg_perigee_rad)
      .def_readonly("mean_anomaly_rad", &Tle::mean_anomaly_rad)
      .def_readonly("mean_motion_rev_day", &Tle::mean_motion_rev_day)
      .def_readonly("bstar_per_earth_radii", &Tle::bstar_per_earth_radii)
      .def("__repr__", [](const Tle& t) {
        return "<magcal.Tle " + std::to_string(t.satellite_number) + " " + t.name + ">";
      });
  m.def(
      "read_tle_file",
      [](const std::string& path, bool verify_checksum) {
        orbit::TleParseOptions o;
        o.verify_checksum = verify_checksum;
        return orbit::ReadTleFile(path, o);
      },
      py::arg("path"), py::arg("verify_checksum") = true, "Every element set of a file.");
  m.def("select_tle", &orbit::SelectTle, py::arg("sets"), py::arg("name_or_number"),
        py::arg("context") = "", py::return_value_policy::copy);

  py::class_<Sgp4>(m, "Sgp4", "SGP4/SDP4 (Vallado et al. 2006) on one element set; TEME frame.")
      .def(py::init([](const Tle& tle) { return Sgp4(tle); }), py::arg("tle"))
      .def_property_readonly("init_status",
                             [](const Sgp4& s) { return static_cast<int>(s.init_status()); })
      .def_property_readonly("deep_space", &Sgp4::deep_space)
      .def_property_readonly("tle", &Sgp4::tle)
      .def(
          "propagate",
          [](const Sgp4& s, const Array& unix_s) {
            const auto t = Vec(unix_s, "unix_s");
            py::array_t<double> r = NewRows3(t.size()), v = NewRows3(t.size());
            py::array_t<int> status(t.size());
            auto rm = Rows3Mut(r);
            auto vm = Rows3Mut(v);
            int* st = status.mutable_data();
            {
              py::gil_scoped_release release;
              for (Eigen::Index i = 0; i < t.size(); ++i) {
                const orbit::Sgp4Result res = s.PropagateUnix(t[i]);
                rm.col(i) = res.r_teme_km;
                vm.col(i) = res.v_teme_km_s;
                st[i] = static_cast<int>(res.status);
              }
            }
            return py::make_tuple(r, v, status);
          },
          py::arg("unix_s"),
          "(r_teme_km (N, 3), v_teme_km_s (N, 3), status (N,) int: 0 ok, 1-6 Vallado's error "
          "codes) at Unix UTC seconds (N,); GIL released.")
      .def(
          "positions_ecef_km",
          [](const Sgp4& s, const Array& unix_s) {
            const Eigen::VectorXd t = Vec(unix_s, "unix_s");
            Eigen::Matrix3Xd r;
            {
              py::gil_scoped_release release;
              r = orbit::PositionsEcefKm(s, t);
            }
            return ToRows(r);
          },
          py::arg("unix_s"),
          "ECEF positions (N, 3) (km) at Unix UTC seconds; ValueError at the first failing time.");
  m.def(
      "teme_to_ecef",
      [](const Array& unix_s, const Array& r_teme_km) {
        const auto t = Vec(unix_s, "unix_s");
        const auto r = Rows3(r_teme_km, "r_teme_km");
        if (t.size() != r.cols()) throw InputError("unix_s and r_teme_km differ in length");
        py::array_t<double> out = NewRows3(t.size());
        auto o = Rows3Mut(out);
        for (Eigen::Index i = 0; i < t.size(); ++i) {
          o.col(i) = orbit::EcefFromTeme(JulianDateFromUnix(t[i])) * r.col(i);
        }
        return out;
      },
      py::arg("unix_s"), py::arg("r_teme_km"),
      "TEME -> ECEF positions (km) (GMST IAU-82, UT1 = UTC, no polar motion).");
  m.def("sgp4_status_message", [](int s) {
    return std::string(orbit::Sgp4StatusMessage(static_cast<orbit::Sgp4Status>(s)));
  });
}

}  // namespace magcal::python
