// smlc run FILE [--out DIR] [--set k=v]... : one scenario (each of its [[runs]]), the results
// contract, a table.
#include <iostream>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/report.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::cli {
namespace {

struct Options {
  std::string file;
  std::string out;
  std::vector<std::string> set;
  bool no_plots = false;
  bool no_analysis = false;
};

// One run: the prediction (its warnings before the run), the run, the results in dir, the
// headline table.
scenario::RunOutput run_one(const scenario::Scenario& s, const std::filesystem::path& dir,
                            const Options& opt) {
  const std::string who = s.run.empty() ? "smlc run: " : "smlc run: run " + s.run + ": ";
  scenario::RunOptions ro;
  ro.analyze = !opt.no_analysis;
  // The prediction first, so that its warning comes before the run.
  std::vector<scenario::ControllerOutcome> predicted;
  std::vector<std::string> warnings;
  if (ro.analyze) {
    scenario::predict_convergence(s, predicted, warnings, [&](const std::string& line) {
      std::cerr << who << "analysis: " << line << "\n";
    });
    for (const auto& w : warnings) std::cerr << who << "warning: " << w << "\n";
  }
  ro.analyze = false;
  scenario::RunOutput run = scenario::run_scenario(s, ro);
  for (auto& c : run.controllers) {
    for (const auto& p : predicted) {
      if (p.name == c.name) {
        c.convergence = p.convergence;
        c.convergence_error = p.convergence_error;
      }
    }
  }
  run.warnings = warnings;
  for (const auto& c : run.controllers) {
    if (c.status == sim::RunStatus::kDiverged) {
      std::cerr << who << "controllers." << c.name << " diverged at t = " << *c.diverged_at_s
                << " s (" << c.diverged_cause
                << (c.diverged_cause == "bound"
                        ? ": |e| exceeded " + io::shortest(run.sim.divergence_bound_um) + " um"
                        : ": the state turned non-finite")
                << "); its trace stops there, the other controllers went on\n";
    }
  }
  io::WriteOptions wo;
  wo.plots = !opt.no_plots;
  io::write_results(run, dir, wo);
  const double samples = static_cast<double>(run.sim.ticks) * s.controllers.size();
  if (!s.run.empty()) std::cout << "run " << s.run << ":\n";
  std::cout << scenario::headline_table(run);
  std::cout << "wrote " << dir.string() << "/ (summary.json, timeseries.csv, psd.csv, " << s.name
            << ".mat" << (wo.plots ? ", error.png, period_rms.png, spectrum.png" : "") << "); "
            << run.sim.ticks << " samples x " << s.controllers.size() << " controllers in "
            << run.wall_s << " s (" << (run.wall_s > 0 ? samples / run.wall_s : 0)
            << " samples/s)\n";
  return run;
}

}  // namespace

void add_run_command(CLI::App& app) {
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "run",
      "Run one scenario: writes summary.json, timeseries.csv, psd.csv, a .mat and PNG plots, "
      "prints the headline metrics. A scenario with [[runs]] writes one folder per run "
      "(DIR/<run>/, the same files) and DIR/summary.json listing the runs.\n"
      "Example: smlc run scenarios/examples/vcm_60hz_pd_vs_smlc.toml --out out/example "
      "--set controllers.smlc.N=20");
  cmd->add_option("FILE", opt->file, "scenario file (TOML, or a summary.json to rerun)")
      ->required();
  cmd->add_option("--out", opt->out, "output folder (default: smlc-results/<scenario name>)");
  cmd->add_option("--set", opt->set,
                  "override a key: --set key=value (repeatable; applied after a run's own set)");
  cmd->add_flag("--no-plots", opt->no_plots, "skip the PNG plots");
  cmd->add_flag("--no-analysis", opt->no_analysis,
                "skip the convergence prediction of the learning controllers");
  cmd->callback([opt] {
    // Every run is validated before the first one starts: a bad run writes nothing.
    const scenario::RunsLoadResult loaded = load_runs_or_exit("run", opt->file, opt->set);
    const std::vector<scenario::Scenario>& runs = loaded.scenarios;
    const std::filesystem::path dir = opt->out.empty()
                                          ? std::filesystem::path("smlc-results") / runs[0].name
                                          : std::filesystem::path(opt->out);
    if (runs.size() == 1 && runs[0].run.empty()) {
      (void)run_one(runs[0], dir, *opt);
      return;
    }
    // Runs: DIR/<run>/ each with the results contract; DIR/summary.json lists them, each with
    // its overrides, its folder, its resolved config and its controllers (DESIGN.md section 6).
    std::vector<std::string> summaries;
    for (const scenario::Scenario& s : runs) {
      summaries.push_back(io::summary_json(run_one(s, dir / s.run, *opt)));
    }
    io::write_file_atomic(dir / "summary.json", io::runs_summary_json(loaded.runs, summaries));
    std::cout << "wrote " << dir.string() << "/summary.json (" << runs.size() << " runs)\n";
  });
}

}  // namespace smlc::cli
