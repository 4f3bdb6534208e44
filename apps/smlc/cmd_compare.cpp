// smlc compare FILE [--controllers a,b] [--out DIR] [--set k=v]... [--all-cases | --cases LIST]
// [--no-timing]: the learning
// controllers of a scenario side by side (scenario/compare.hpp, docs/controllers.md).
#include <iostream>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/benchmark/ieej.hpp"
#include "smlc/io/files.hpp"
#include "smlc/scenario/compare.hpp"

namespace smlc::cli {
namespace {

struct Options {
  std::string file;
  std::string out;
  std::vector<std::string> set;
  std::vector<std::string> controllers;
  std::vector<std::string> perturb;
  bool all_cases = false;
  std::string cases;
  bool no_plot = false;
  bool no_timing = false;
};

}  // namespace

void add_compare_command(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "compare",
      "Compare the learning controllers of a scenario (smlc*, rc*, afc* on the same baseline) "
      "by the same rules: convergence periods, residual RPE, NRPE 3 sigma, |S| between "
      "harmonics, period mismatch, plant perturbation, step cost and memory. Writes "
      "compare.csv, compare.json, compare_periods.csv and compare.png in --out.\n"
      "Example: smlc compare scenarios/compare/vcm_100khz.toml --out out/compare");
  cmd->add_option("FILE", opt->file, "scenario file (TOML)")->required();
  cmd->add_option("--out", opt->out, "output folder (default: smlc-results/<scenario>-compare)");
  cmd->add_option("--set", opt->set, "override a key: --set key=value (repeatable)");
  cmd->add_option("--controllers", opt->controllers,
                  "the controllers to compare (comma-separated; the baseline is always kept)")
      ->delimiter(',');
  cmd->add_option("--perturb", opt->perturb,
                  "overrides of the perturbed-plant run (default: vcm k x 1.25, f1 and f2 x 0.9; "
                  "ieej_v1 another case)");
  cmd->add_flag("--all-cases", opt->all_cases,
                "ieej_v1: every case 1..30 (plant.case), one table each and a table over the "
                "cases (compare_cases.txt), compare.csv with a case column");
  cmd->add_option("--cases", opt->cases,
                  "ieej_v1: these cases only, as --all-cases (e.g. 1-30, 1,5,15 or 1-5,15: "
                  "smlc benchmark ieej's syntax)");
  cmd->add_flag("--no-timing", opt->no_timing,
                "skip the ns/step timing loop (ns/step printed as 0)");
  cmd->add_flag("--no-plot", opt->no_plot, "skip compare.png");
  cmd->callback([opt] {
    std::vector<std::vector<std::string>> sets;
    if (opt->all_cases && !opt->cases.empty()) {
      throw CliExit(2, "smlc compare: --all-cases and --cases: give one of them, nothing written");
    }
    std::vector<int> cases;
    try {
      if (opt->all_cases) cases = ieej::parse_cases("1-30");
      if (!opt->cases.empty()) cases = ieej::parse_cases(opt->cases);
    } catch (const std::invalid_argument& e) {
      throw CliExit(2, std::string("smlc compare: ") + e.what() + ", nothing written");
    }
    const bool per_case = !cases.empty();
    const std::string labels = "plant.case " + (opt->all_cases ? "1-30" : opt->cases);
    if (per_case) {
      for (int c : cases) {
        auto s = opt->set;
        s.push_back("plant.case=" + std::to_string(c));
        sets.push_back(s);
      }
    } else {
      sets.push_back(opt->set);
    }
    // Every case is validated before the first one runs: bad input writes nothing.
    std::vector<scenario::Scenario> scenarios;
    for (const auto& s : sets) scenarios.push_back(load_or_exit("compare", opt->file, s));
    if (per_case && scenarios.front().plant.type != "ieej_v1") {
      throw CliExit(2, std::string("smlc compare: ") +
                           (opt->all_cases ? "--all-cases" : "--cases") + ": plant.type = \"" +
                           scenarios.front().plant.type +
                           "\": the cases are the IEEJ benchmark's (plant.type = \"ieej_v1\"), "
                           "nothing written");
    }
    scenario::CompareOptions co;
    co.controllers = opt->controllers;
    co.perturb = opt->perturb;
    co.timing = !opt->no_timing;
    std::string csv, table, json = per_case ? "[\n" : "", periods;
    std::vector<scenario::CompareResult> results;
    for (std::size_t i = 0; i < scenarios.size(); ++i) {
      scenario::CompareResult r;
      try {
        r = scenario::compare(scenarios[i], co);
      } catch (const std::invalid_argument& e) {
        throw CliExit(2, std::string("smlc compare: ") + e.what() + "\nnothing written");
      } catch (const std::runtime_error& e) {
        throw CliExit(1, e.what());
      }
      const std::string t = scenario::compare_table(r);
      const std::string case_no = per_case ? std::to_string(cases[i]) : "";
      std::cout << (per_case ? "case " + case_no + ": " : "") << t;
      table += t;
      std::string c = scenario::compare_csv(r);
      if (per_case) {
        std::string rows;
        std::size_t pos = 0, line = 0;
        while (pos < c.size()) {
          const std::size_t nl = c.find('\n', pos);
          const std::string l = c.substr(pos, nl - pos);
          if (line == 0) {
            if (i == 0) rows += "case," + l + "\n";
          } else {
            rows += case_no + "," + l + "\n";
          }
          pos = nl + 1;
          ++line;
        }
        c = rows;
        json += (i ? ",\n" : "") + scenario::compare_json(r);
        results.push_back(std::move(r));
      } else {
        json = scenario::compare_json(r);
        periods = scenario::compare_periods_csv(r);
      }
      csv += c;
    }
    std::string over_cases;
    if (per_case) {
      json += "]\n";
      over_cases = scenario::compare_cases_table(results, labels);
      std::cout << over_cases;
    }
    const std::filesystem::path dir =
        opt->out.empty() ? io::path_in("smlc-results", scenarios.front().name, "-compare")
                         : std::filesystem::path(opt->out);
    io::ensure_directory(dir);
    io::write_file_atomic(dir / "compare.csv", csv);
    io::write_file_atomic(dir / "compare.json", json);
    io::write_file_atomic(dir / "compare.txt", table);
    if (per_case) io::write_file_atomic(dir / "compare_cases.txt", over_cases);
    if (!periods.empty()) {
      io::write_file_atomic(dir / "compare_periods.csv", periods);
      if (!opt->no_plot) {
        io::run_plot_script("plot_compare.py", {"--csv", (dir / "compare_periods.csv").string()},
                            dir / "compare.png");
      }
    }
    std::cout << "wrote " << dir.string() << "/ (compare.csv, compare.json, compare.txt"
              << (per_case ? ", compare_cases.txt" : "")
              << (periods.empty() ? "" : ", compare_periods.csv")
              << (!periods.empty() && !opt->no_plot ? ", compare.png" : "") << ")\n";
  });
}

}  // namespace smlc::cli
