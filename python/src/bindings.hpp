// The smlc Python module (issue 16): shared declarations of the binding files.
// Each file binds one layer: lti.cpp the linear-systems toolkit, kernels.cpp the real-time
// blocks (blocks.cpp: the LTI controller, RC, AFC), benchmark.cpp the IEEJ benchmark, scenario.cpp
// the scenario runner (run, analyze, sweep, reproduce).
#pragma once
#include <pybind11/pybind11.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "smlc/control/problem.hpp"

namespace smlc::python {

namespace py = pybind11;

/// One problem as the CLI prints it (key, value, rule, and where it came from).
struct ProblemRecord {
  std::string key, value, rule, severity, file, run, text;
  int line = 0, column = 0;
};

/// Raised as smlc.ConfigError (a ValueError) with every problem: see module.cpp's translator.
class ConfigErrorEx : public std::invalid_argument {
 public:
  ConfigErrorEx(const std::string& what, std::vector<ProblemRecord> problems)
      : std::invalid_argument(what), problems_(std::move(problems)) {}
  [[nodiscard]] const std::vector<ProblemRecord>& problems() const noexcept { return problems_; }

 private:
  std::vector<ProblemRecord> problems_;
};

/// A controller-level problem (no file position), as find_problems() gives it.
ProblemRecord record_of(const Problem& p);

/// Issues each warning of `problems` with Python's warnings.warn (UserWarning).
void warn_problems(const std::vector<Problem>& problems);

void bind_lti(py::module_& m);
void bind_kernels(py::module_& m);
void bind_blocks(py::module_& m);
void bind_benchmark(py::module_& m);
void bind_scenario(py::module_& m);
void bind_reproduce(py::module_& m);

}  // namespace smlc::python
