// smlc run FILE [--out DIR] [--set k=v]... : one scenario, the results contract, a table.
#include <iostream>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/report.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::cli {

void add_run_command(CLI::App& app) {
  struct Options {
    std::string file;
    std::string out;
    std::vector<std::string> set;
    bool no_plots = false;
    bool no_analysis = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "run",
      "Run one scenario: writes summary.json, timeseries.csv, psd.csv, a .mat and PNG plots, "
      "prints the headline metrics.\n"
      "Example: smlc run scenarios/examples/vcm_60hz_pd_vs_smlc.toml --out out/example "
      "--set controllers.smlc.N=20");
  cmd->add_option("FILE", opt->file, "scenario file (TOML, or a summary.json to rerun)")
      ->required();
  cmd->add_option("--out", opt->out, "output folder (default: smlc-results/<scenario name>)");
  cmd->add_option("--set", opt->set, "override a key: --set key=value (repeatable)");
  cmd->add_flag("--no-plots", opt->no_plots, "skip the PNG plots");
  cmd->add_flag("--no-analysis", opt->no_analysis,
                "skip the convergence prediction of the learning controllers");
  cmd->callback([opt] {
    const scenario::Scenario s = load_or_exit("run", opt->file, opt->set);
    scenario::RunOptions ro;
    ro.analyze = !opt->no_analysis;
    // The prediction first, so that its warning comes before the run.
    std::vector<scenario::ControllerOutcome> predicted;
    std::vector<std::string> warnings;
    if (ro.analyze) {
      scenario::predict_convergence(s, predicted, warnings);
      for (const auto& w : warnings) std::cerr << "smlc run: warning: " << w << "\n";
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
        std::cerr << "smlc run: controllers." << c.name << " diverged at t = " << *c.diverged_at_s
                  << " s (" << c.diverged_cause
                  << (c.diverged_cause == "bound"
                          ? ": |e| exceeded " + io::shortest(run.sim.divergence_bound_um) + " um"
                          : ": the state turned non-finite")
                  << "); its trace stops there, the other controllers went on\n";
      }
    }
    const std::filesystem::path dir = opt->out.empty()
                                          ? std::filesystem::path("smlc-results") / s.name
                                          : std::filesystem::path(opt->out);
    io::WriteOptions wo;
    wo.plots = !opt->no_plots;
    io::write_results(run, dir, wo);
    const double samples = static_cast<double>(run.sim.ticks) * s.controllers.size();
    std::cout << scenario::headline_table(run);
    std::cout << "wrote " << dir.string() << "/ (summary.json, timeseries.csv, psd.csv, " << s.name
              << ".mat" << (wo.plots ? ", error.png, period_rms.png, spectrum.png" : "") << "); "
              << run.sim.ticks << " samples x " << s.controllers.size() << " controllers in "
              << run.wall_s << " s (" << (run.wall_s > 0 ? samples / run.wall_s : 0)
              << " samples/s)\n";
  });
}

}  // namespace smlc::cli
