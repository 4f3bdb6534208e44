// smlc reproduce [--out DIR] [--only fig5,fig8,...]: the paper's study, claim by claim.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "smlc/io/files.hpp"
#include "smlc/reproduce/claims.hpp"
#include "smlc/reproduce/reproduce.hpp"

namespace smlc::cli {

void add_reproduce_command(CLI::App& app) {
  struct Options {
    std::string out = "smlc-results";
    std::string only;
    int jobs = 0;
    bool no_plots = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "reproduce",
      "Rerun every simulation and experiment of the paper (scenarios/*.toml), plot them like "
      "the paper's figures, and report claim by claim what holds (DIR/report.md, "
      "DIR/claims.json). Exits 0 whatever the verdicts.\n"
      "Example: smlc reproduce --out smlc-results --only fig5,fig8");
  cmd->add_option("--out", opt->out, "output folder (default: smlc-results)");
  auto* only_opt =
      cmd->add_option("--only", opt->only,
                      "comma-separated subset of fig2to4,fig5,fig6,fig7,fig8,fig12,fig13,sec4");
  cmd->add_option("--jobs", opt->jobs,
                  "threads for the simulations, 1 to 1024 (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_flag("--no-plots", opt->no_plots, "skip the PNG plots");
  cmd->callback([opt, only_opt] {
    const auto t0 = std::chrono::steady_clock::now();
    const auto since = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    reproduce::ReproduceOptions ro;
    ro.scenarios_dir = io::data_dir() / "scenarios";
    ro.jobs = opt->jobs;
    std::stringstream ss(opt->only);
    for (std::string id; std::getline(ss, id, ',');) ro.only.push_back(id);
    // An empty --only (or an empty id in it) selects nothing: refused, never "everything".
    if (only_opt->count() > 0 && (ro.only.empty() || opt->only.back() == ',' ||
                                  std::find(ro.only.begin(), ro.only.end(), "") != ro.only.end())) {
      throw CliExit(2, "smlc reproduce: --only \"" + opt->only +
                           "\": an empty scenario id (give ids separated by commas, for "
                           "example --only fig5,fig8; without --only every scenario runs)");
    }
    std::mutex mu;
    ro.progress = [&](const std::string& what, double wall_s) {
      std::lock_guard<std::mutex> lock(mu);
      char b[64];
      std::snprintf(b, sizeof b, "%7.2f s  ", since());
      std::cerr << "smlc reproduce: " << b << what;
      if (wall_s > 0) std::cerr << " (" << wall_s << " s)";
      std::cerr << "\n";
    };
    std::cerr << "smlc reproduce: scenarios from " << ro.scenarios_dir.string() << "\n";
    const std::filesystem::path dir(opt->out);
    // The plot processes start (importing matplotlib) once the scenarios are valid and run
    // beside the simulations: each scenario's results are written, and its figures queued, as
    // soon as its runs are done.
    std::optional<reproduce::PlotBatch> plots;
    ro.runs_start = [&] {
      io::ensure_directory(dir);
      if (!opt->no_plots) {
        plots.emplace(dir, 2, [&](const std::string& id, bool ok) {
          ro.progress(ok ? "plots of " + id + " drawn" : "plots of " + id + " FAILED", 0.0);
        });
      }
    };
    ro.scenario_done = [&](const reproduce::ScenarioResult& r) {
      reproduce::write_scenario_results(r, dir);
      for (const auto& [rel, text] : reproduce::plot_tables(r)) {
        io::write_file_atomic(dir / rel, text);
      }
      if (plots) plots->submit(r.id);
    };
    const std::vector<reproduce::ScenarioResult> results = reproduce::run_paper_scenarios(ro);
    const std::vector<reproduce::Claim> claims = reproduce::evaluate_claims(results);
    io::write_file_atomic(dir / "claims.json", reproduce::claims_json(claims));
    io::write_file_atomic(dir / "report.md", reproduce::report_markdown(results, claims));
    std::cerr << "smlc reproduce: " << since() << " s  results written\n";
    if (plots) {
      plots->finish();
      std::cerr << "smlc reproduce: " << since() << " s  plots drawn\n";
    }
    std::cout << "\n" << reproduce::claims_table_text(claims) << "\n";
    for (const auto& c : claims) {
      std::cout << "- " << c.claim << " [" << reproduce::to_string(c.verdict) << "]: " << c.why
                << "\n";
    }
    std::cout << "\nreport: " << (dir / "report.md").string()
              << "  claims: " << (dir / "claims.json").string() << "  (" << since() << " s)\n";
  });
}

}  // namespace smlc::cli
