// Bindings of the partial-sum API (magcal/estimation/partial_sums.h), the basis of magcal.dask.
#include "bindings.h"
#include "magcal/core/dataset.h"
#include "magcal/estimation/partial_sums.h"

namespace magcal::python {

void BindPartialSums(py::module_& m) {
  py::class_<SumRequest>(m, "SumRequest",
                         "What one pass of a fit asks every chunk for (picklable: a flat array).")
      .def_property_readonly("pass_", [](const SumRequest& r) { return static_cast<int>(r.pass); })
      .def_readonly("x", &SumRequest::x, "extended parameter vector [packed (9 + 3K), R (nT)]")
      .def("to_vector", &SumRequest::ToVector)
      .def_static("from_vector", [](const Eigen::VectorXd& v) { return SumRequest::FromVector(v); })
      .def(py::pickle([](const SumRequest& r) { return r.ToVector(); },
                      [](const Eigen::VectorXd& v) { return SumRequest::FromVector(v); }));

  py::class_<PartialSums>(m, "PartialSums",
                          "Sums of one pass over one or more chunks; add them with +.")
      .def_property_readonly("pass_", [](const PartialSums& s) { return static_cast<int>(s.pass); })
      .def_readonly("count", &PartialSums::count)
      .def_readonly("total", &PartialSums::total)
      .def_readonly("jtj", &PartialSums::jtj)
      .def_readonly("jtr", &PartialSums::jtr)
      .def_readonly("cost", &PartialSums::cost, "½Σρ(r²) (nT²)")
      .def_readonly("outliers", &PartialSums::outliers)
      .def("__iadd__", [](PartialSums& a, const PartialSums& b) -> PartialSums& { return a += b; })
      .def("__add__",
           [](const PartialSums& a, const PartialSums& b) {
             PartialSums c = a;
             c += b;
             return c;
           })
      .def("to_vector", &PartialSums::ToVector)
      .def_static("from_vector",
                  [](const Eigen::VectorXd& v) { return PartialSums::FromVector(v); })
      .def(py::pickle([](const PartialSums& s) { return s.ToVector(); },
                      [](const Eigen::VectorXd& v) { return PartialSums::FromVector(v); }));

  m.def(
      "accumulate_chunk",
      [](const Dataset& chunk, Eigen::Index offset, const SumRequest& request, int threads) {
        py::gil_scoped_release release;
        return AccumulateChunk(chunk, offset, request, threads);
      },
      py::arg("chunk"), py::arg("offset"), py::arg("request"), py::arg("threads") = 1,
      "The sums of one chunk (first sample at global index `offset`) for a request; GIL "
      "released.");
}

}  // namespace magcal::python
