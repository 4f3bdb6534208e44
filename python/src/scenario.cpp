// The scenario runner from Python: smlc.run (a file or a dict; results in memory, files only
// with out=), smlc.sweep. Invalid scenarios raise smlc.ConfigError with every problem the CLI
// prints (ScenarioProblem: file, line, column, key, value, rule). The simulation runs with the
// GIL released. The traces are handed to numpy without a copy (arrays over the RunOutput's
// vectors, which the arrays keep alive).
#include "smlc/scenario/scenario.hpp"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "smlc/analysis/convergence_json.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/sweep.hpp"

namespace smlc::python {

namespace {

using namespace pybind11::literals;
namespace fs = std::filesystem;

/// One run's output, shared with the numpy arrays viewing its traces.
struct Run {
  std::shared_ptr<const scenario::RunOutput> out;
};

ProblemRecord record_of(const scenario::ScenarioProblem& p) {
  ProblemRecord r = smlc::python::record_of(p.problem);
  r.file = p.file;
  r.line = p.line;
  r.column = p.column;
  r.run = p.run;
  r.text = p.to_string();
  return r;
}

/// Raises ConfigError (as the CLI's exit 2: every problem, errors and warnings, in order) when
/// the scenario did not load; warns its warnings otherwise.
void report(const std::string& command, const std::string& label, bool ok,
            const std::vector<scenario::ScenarioProblem>& problems) {
  if (!ok) {
    std::size_t errors = 0;
    std::vector<ProblemRecord> records;
    std::string msg = "smlc " + command + ": ";
    for (const auto& p : problems) {
      errors += p.is_error();
      records.push_back(record_of(p));
    }
    msg.append(std::to_string(errors)).append(errors == 1 ? " problem" : " problems");
    msg.append(" in ").append(label).append(", nothing written:");
    for (const auto& p : problems) msg.append("\n").append(p.to_string());
    throw ConfigErrorEx(msg, std::move(records));
  }
  for (const auto& p : problems) {
    if (PyErr_WarnEx(PyExc_UserWarning, p.to_string().c_str(), 2) != 0) {
      throw py::error_already_set();
    }
  }
}

/// Every run of a scenario file (`text` empty) or of a JSON text (a dict's, labelled `label`).
scenario::RunsLoadResult load(const std::string& command, const std::string& path,
                              const std::string& text, const std::string& label,
                              const std::vector<std::string>& overrides) {
  scenario::LoadOptions opt;
  opt.overrides = overrides;
  scenario::RunsLoadResult r;
  {
    py::gil_scoped_release unlocked;
    r = text.empty()
            ? scenario::load_scenario_runs(path, opt)
            : scenario::load_scenario_runs_text(text, label, fs::current_path(), opt, true);
  }
  report(command, text.empty() ? path : label, r.ok(), r.problems);
  return r;
}

py::tuple run(const std::string& path, const std::string& text, const std::string& label,
              const std::vector<std::string>& overrides, bool analyze, bool psd,
              const std::optional<std::string>& out_dir, bool plots) {
  const scenario::RunsLoadResult loaded = load("run", path, text, label, overrides);
  std::vector<Run> runs;
  std::vector<std::string> summaries;
  const bool multi = !(loaded.scenarios.size() == 1 && loaded.scenarios[0].run.empty());
  for (const scenario::Scenario& s : loaded.scenarios) {
    scenario::RunOptions ro;
    ro.analyze = analyze;
    ro.psd = psd;
    std::shared_ptr<scenario::RunOutput> out;
    {
      py::gil_scoped_release unlocked;
      out = std::make_shared<scenario::RunOutput>(scenario::run_scenario(s, ro));
      if (out_dir) {
        io::WriteOptions wo;
        wo.plots = plots;
        io::write_results(*out, multi ? fs::path(*out_dir) / s.run : fs::path(*out_dir), wo);
      }
    }
    const std::string who = s.run.empty() ? "" : "run " + s.run + ": ";
    for (const auto& w : out->warnings) {
      if (PyErr_WarnEx(PyExc_UserWarning, (who + w).c_str(), 2) != 0) {
        throw py::error_already_set();
      }
    }
    if (multi) summaries.push_back(io::summary_json(*out));
    runs.push_back({out});
  }
  std::optional<std::string> combined;
  if (multi) {
    combined = io::runs_summary_json(loaded.runs, summaries);
    if (out_dir) io::write_file_atomic(fs::path(*out_dir) / "summary.json", *combined);
  }
  return py::make_tuple(runs, combined);
}

/// A read-only float64 array over `v` (no copy), keeping `owner` alive; NaN-padded to `n`
/// (a copy) when the trace stopped early (a diverged controller), as the .mat holds it.
py::array column(const std::vector<double>& v, std::size_t n, const py::object& owner) {
  py::array_t<double> a;
  if (v.size() == n) {
    a = py::array_t<double>({static_cast<py::ssize_t>(n)}, {sizeof(double)}, v.data(), owner);
  } else {
    a = py::array_t<double>(static_cast<py::ssize_t>(n));
    double* d = a.mutable_data();
    for (std::size_t k = 0; k < n; ++k) {
      d[k] = k < v.size() ? v[k] : std::numeric_limits<double>::quiet_NaN();
    }
  }
  a.attr("flags").attr("writeable") = false;
  return a;
}

}  // namespace

void bind_scenario(py::module_& m) {
  py::class_<Run>(m, "_Run")
      .def_property_readonly("name",
                             [](const Run& r) {
                               return r.out->scenario.run.empty() ? r.out->scenario.name
                                                                  : r.out->scenario.run;
                             })
      .def_property_readonly("warnings", [](const Run& r) { return r.out->warnings; })
      .def_property_readonly("wall_s", [](const Run& r) { return r.out->wall_s; })
      .def_property_readonly("ticks", [](const Run& r) { return r.out->sim.ticks; })
      .def("summary_json", [](const Run& r) { return io::summary_json(*r.out); })
      .def("timeseries_csv", [](const Run& r) { return io::timeseries_csv(*r.out); })
      .def("columns", [](const py::object& self) {
        const Run& r = self.cast<const Run&>();
        const std::size_t n = r.out->sim.time_s.size();
        py::list cols;
        cols.append(py::make_tuple("t_s", column(r.out->sim.time_s, n, self)));
        for (const io::TimeseriesColumn& c : io::timeseries_columns(*r.out)) {
          cols.append(py::make_tuple(c.name, column(*c.data, n, self)));
        }
        return cols;
      });
  m.def("_run", &run, "path"_a, "text"_a, "label"_a, "overrides"_a, "analyze"_a, "psd"_a, "out"_a,
        "plots"_a);
  m.def("_validate", [](const std::string& path, const std::string& text, const std::string& label,
                        const std::vector<std::string>& overrides) {
    const scenario::RunsLoadResult r = load("validate", path, text, label, overrides);
    std::vector<std::string> configs;
    for (const auto& s : r.scenarios) configs.push_back(scenario::to_json(s));
    return configs;
  });
  m.def(
      "_analyze",
      [](const std::string& path, const std::string& text, const std::string& label,
         const std::vector<std::string>& overrides, const std::string& run) {
        // As `smlc analyze FILE`: one scenario (or one of its [[runs]]), no closed-loop check.
        scenario::LoadOptions opt;
        opt.overrides = overrides;
        opt.check_closed_loop = false;
        opt.run = run;
        scenario::LoadResult r;
        {
          py::gil_scoped_release unlocked;
          r = text.empty()
                  ? scenario::load_scenario(path, opt)
                  : scenario::load_scenario_text(text, label, fs::current_path(), opt, true);
        }
        report("analyze", text.empty() ? path : label, r.ok(), r.problems);
        std::vector<std::tuple<std::string, std::string, std::string>> out;
        for (const scenario::ControllerConfig& c : r.scenario->controllers) {
          if (!c.learning) continue;
          analysis::ConvergenceReport rep;
          {
            py::gil_scoped_release unlocked;
            rep = analysis::analyze_convergence(scenario::convergence_inputs(*r.scenario, c));
          }
          out.emplace_back(c.name, analysis::report_json(rep), analysis::format_report(rep));
        }
        return out;
      },
      "path"_a, "text"_a, "label"_a, "overrides"_a, "run"_a);
  m.def(
      "_sweep",
      [](const std::string& file, const std::vector<std::string>& sets,
         const std::vector<std::string>& vary, int jobs) {
        std::vector<scenario::SweepAxis> axes;
        for (const auto& v : vary) axes.push_back(scenario::parse_axis(v));
        // The grid's first point is validated like a scenario: ConfigError with its problems.
        (void)load("sweep", file, "", file, sets);
        scenario::SweepResult r;
        {
          py::gil_scoped_release unlocked;
          r = scenario::run_sweep(file, sets, axes, jobs);
        }
        return py::make_tuple(r.header, r.rows.size(), scenario::sweep_csv(r), r.wall_s);
      },
      "file"_a, "sets"_a, "vary"_a, "jobs"_a);
}

}  // namespace smlc::python
