// The IEEJ HDD track-following benchmark (benchmark/ieej.hpp) from Python: smlc.benchmark("ieej",
// ...) runs the protocol with the GIL released and returns summary.json's content (as text, the
// Python side parses it), the table as printed and the RRO table used; with out=, the folder
// `smlc benchmark ieej --out` writes (summary.json, report.md, rro_table.csv, plots).
#include <pybind11/stl.h>

#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "smlc/benchmark/ieej.hpp"

namespace smlc::python {

namespace {

using namespace pybind11::literals;

py::tuple run_ieej(const std::string& controllers, const std::string& cases, int revolutions,
                   const std::optional<std::string>& rro_table, std::uint64_t seed, int jobs,
                   const std::optional<std::string>& out, bool plots) {
  ieej::BenchmarkOptions o;
  o.controllers.clear();
  std::stringstream list(controllers);
  std::string item;
  while (std::getline(list, item, ',')) o.controllers.push_back(item);
  o.cases = ieej::parse_cases(cases);  // std::invalid_argument -> ValueError, naming the text
  o.revolutions = revolutions;
  o.rro_table_file = rro_table.value_or("");
  o.seed = seed;
  o.jobs = jobs;
  ieej::validate(o);
  if (!o.rro_table_file.empty()) (void)ieej::load_rro_table(o.rro_table_file);
  std::string summary, table;
  std::vector<double> rro;
  {
    py::gil_scoped_release unlocked;
    const ieej::BenchmarkResult r = ieej::run_benchmark(o);
    summary = ieej::summary_json(r);
    table = ieej::format_table(r);
    rro = r.table;
    if (out) ieej::write_outputs(r, *out, plots);
  }
  return py::make_tuple(summary, table, rro);
}

}  // namespace

void bind_benchmark(py::module_& m) {
  m.def("_benchmark_ieej", &run_ieej, "controllers"_a, "cases"_a, "revolutions"_a, "rro_table"_a,
        "seed"_a, "jobs"_a, "out"_a, "plots"_a);
}

}  // namespace smlc::python
