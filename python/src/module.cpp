// The `magcal._magcal` extension: thin bindings over the library (see docs/python.md).
#include "bindings.h"
#include "magcal/version.h"

PYBIND11_MODULE(_magcal, m) {
  namespace py = pybind11;
  m.doc() = "magcal: attitude-independent magnetometer calibration (C++ core).";
  // Bad input is a ValueError with the library's message (what the CLI prints after "error:").
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const magcal::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.attr("__version__") = MAGCAL_VERSION_STRING;
  magcal::python::BindCore(m);
  magcal::python::BindEstimation(m);
  magcal::python::BindPartialSums(m);
  magcal::python::BindField(m);
  magcal::python::BindOrbit(m);
  magcal::python::BindRealtime(m);
  magcal::python::BindSim(m);
  magcal::python::BindFiles(m);
  magcal::python::BindTerms(m);
  magcal::python::BindJobs(m);
}
