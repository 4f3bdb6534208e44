// smlc.reproduce: the paper's study (reproduce/reproduce.hpp) from Python: the claims in
// memory; with out=, DIR/<scenario>/, claims.json and report.md as `smlc reproduce` writes
// them (and the PNG plots with plots=True).
#include "smlc/reproduce/reproduce.hpp"

#include <pybind11/stl.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "smlc/io/files.hpp"
#include "smlc/reproduce/claims.hpp"

namespace smlc::python {

namespace {

using namespace pybind11::literals;

py::tuple reproduce_all(const std::vector<std::string>& only, int jobs,
                        const std::optional<std::string>& out, bool plots) {
  reproduce::ReproduceOptions ro;
  ro.scenarios_dir = io::data_dir() / "scenarios";
  ro.only = only;
  ro.jobs = jobs;
  const std::filesystem::path dir = out ? std::filesystem::path(*out) : std::filesystem::path();
  std::optional<reproduce::PlotBatch> batch;
  if (out) {
    ro.runs_start = [&] {
      io::ensure_directory(dir);
      if (plots) batch.emplace(dir, 2);
    };
    ro.scenario_done = [&](const reproduce::ScenarioResult& r) {
      reproduce::write_scenario_results(r, dir);
      for (const auto& [rel, text] : reproduce::plot_tables(r)) {
        io::write_file_atomic(dir / rel, text);
      }
      if (batch) batch->submit(r.id);
    };
  }
  std::string claims, report;
  {
    py::gil_scoped_release unlocked;
    const std::vector<reproduce::ScenarioResult> results = reproduce::run_paper_scenarios(ro);
    const std::vector<reproduce::Claim> c = reproduce::evaluate_claims(results);
    claims = reproduce::claims_json(c);
    report = reproduce::report_markdown(results, c);
    if (out) {
      io::write_file_atomic(dir / "claims.json", claims);
      io::write_file_atomic(dir / "report.md", report);
      if (batch) batch->finish();
    }
  }
  return py::make_tuple(claims, report);
}

}  // namespace

void bind_reproduce(py::module_& m) {
  m.def("_reproduce", &reproduce_all, "only"_a, "jobs"_a, "out"_a, "plots"_a);
  m.def("_paper_scenario_ids", [] { return reproduce::paper_scenario_ids(); });
}

}  // namespace smlc::python
