// PYBIND11_MODULE(_smlc): the compiled half of the `smlc` package (python/smlc/ is the other).
#include <pybind11/stl.h>

#include "bindings.hpp"

namespace smlc::python {

ProblemRecord record_of(const Problem& p) {
  ProblemRecord r;
  r.key = p.key;
  r.value = p.value;
  r.rule = p.message;
  r.severity = p.severity == Problem::Severity::kError ? "error" : "warning";
  r.text = p.to_string();
  return r;
}

void warn_problems(const std::vector<Problem>& problems) {
  for (const Problem& p : problems) {
    if (p.severity == Problem::Severity::kWarning) {
      if (PyErr_WarnEx(PyExc_UserWarning, p.to_string().c_str(), 1) != 0) {
        throw py::error_already_set();  // warnings turned into errors by the caller's filter
      }
    }
  }
}

}  // namespace smlc::python

PYBIND11_MODULE(_smlc, m) {
  namespace py = pybind11;
  using smlc::python::ConfigErrorEx;
  using smlc::python::ProblemRecord;
  m.doc() = "smlc's C++ core (import smlc, not this module)";
  m.attr("__version__") = SMLC_VERSION;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ConfigErrorEx& e) {
      py::module_ errors = py::module_::import("smlc._errors");
      py::list problems;
      for (const ProblemRecord& r : e.problems()) {
        problems.append(errors.attr("Problem")(r.key, r.value, r.rule, r.severity, r.file, r.line,
                                               r.column, r.run, r.text));
      }
      py::object exc = errors.attr("ConfigError")(e.what(), problems);
      PyErr_SetObject(errors.attr("ConfigError").ptr(), exc.ptr());
    }
  });
  smlc::python::bind_lti(m);
  smlc::python::bind_kernels(m);
  smlc::python::bind_blocks(m);
  smlc::python::bind_benchmark(m);
  smlc::python::bind_scenario(m);
  smlc::python::bind_reproduce(m);
}
