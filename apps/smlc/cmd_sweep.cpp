// smlc sweep FILE --vary key=start:stop:count[:log] ... [--jobs N]: a grid of runs in parallel.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "signals.hpp"
#include "smlc/io/files.hpp"
#include "smlc/scenario/sweep.hpp"

namespace smlc::cli {
namespace {
std::atomic<bool> g_stop{false};
}  // namespace

void add_sweep_command(CLI::App& app) {
  struct Options {
    std::string file, out, metric;
    std::vector<std::string> vary, set;
    int jobs = 0;
    bool no_plot = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "sweep",
      "Run a grid of a scenario in parallel: one CSV table (varied values + headline metrics) "
      "and one PNG plot of a metric. Run i has the seed derive_seed(seed, i): the table does "
      "not depend on --jobs. Ctrl-C keeps the finished rows and marks the table partial (exit "
      "130).\n"
      "Example: smlc sweep scenarios/examples/vcm_60hz_pd_vs_smlc.toml --vary "
      "controllers.smlc.N=10:40:4 --vary controllers.smlc.KL=0.02:0.2:4:log --jobs 2");
  cmd->add_option("FILE", opt->file, "scenario file")->required();
  cmd->add_option("--vary", opt->vary, "key=start:stop:count[:log] (repeatable; 1 or more)")
      ->required();
  cmd->add_option("--set", opt->set, "override a key for every run: --set key=value");
  cmd->add_option("--jobs", opt->jobs, "threads, 1 to 1024 (default: all cores)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--out", opt->out, "output folder (default: smlc-results/<name>-sweep)");
  auto* metric_opt =
      cmd->add_option("--metric", opt->metric,
                      "column to plot (default: the first learning controller's steady_rms_um)");
  cmd->add_flag("--no-plot", opt->no_plot, "skip the PNG plot");
  cmd->callback([opt, metric_opt] {
    std::vector<scenario::SweepAxis> axes;
    try {
      for (const auto& v : opt->vary) axes.push_back(scenario::parse_axis(v));
      scenario::check_axes(axes, opt->set);
    } catch (const std::invalid_argument& e) {
      throw CliExit(2, std::string("smlc sweep: ") + e.what());
    }
    // The file is read once (a FIFO has one reading): the check here and every grid point
    // load from the same text.
    scenario::LoadOptions lo;
    lo.overrides = opt->set;
    try {
      lo.text = std::make_shared<const std::string>(io::read_text_file(opt->file));
    } catch (const std::invalid_argument& e) {
      throw CliExit(2, std::string("smlc sweep: ") + e.what() + ", nothing written");
    }
    const scenario::LoadResult loaded = scenario::load_scenario(opt->file, lo);
    report_problems("sweep", opt->file, loaded.ok(), loaded.problems);
    const scenario::Scenario s = *loaded.scenario;
    // The plotted column exists (checked before any run, not after them all).
    if (metric_opt->count() > 0) {
      const std::vector<std::string> known = scenario::metric_columns(s, true);
      if (std::find(known.begin(), known.end(), opt->metric) == known.end()) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        throw CliExit(2, "smlc sweep: --metric \"" + opt->metric +
                             "\": not a numeric column of the table (the columns are " + list +
                             ")");
      }
    }
    const bool tty = ::isatty(2) != 0;
    g_stop.store(false);
    set_soft_interrupt(&g_stop);  // the first Ctrl-C keeps the finished rows
    scenario::SweepResult r;
    try {
      r = scenario::run_sweep(
          opt->file, opt->set, axes, opt->jobs, &g_stop,
          [tty](std::int64_t done, std::int64_t total) {
            if (!tty) return;
            const int width = 40;
            const int fill = static_cast<int>(width * done / total);
            std::fprintf(stderr, "\r[%.*s%*s] %lld/%lld", fill,
                         "########################################", width - fill, "",
                         static_cast<long long>(done), static_cast<long long>(total));
            if (done == total) std::fprintf(stderr, "\n");
          },
          lo.text);
    } catch (const std::invalid_argument& e) {
      set_soft_interrupt(nullptr);
      throw CliExit(2, std::string("smlc sweep: invalid grid: ") + e.what());
    }
    set_soft_interrupt(nullptr);
    const std::filesystem::path dir = opt->out.empty()
                                          ? io::path_in("smlc-results", s.name, "-sweep")
                                          : std::filesystem::path(opt->out);
    io::ensure_directory(dir);
    io::write_file_atomic(dir / "sweep.csv", scenario::sweep_csv(r));
    std::string metric = opt->metric;
    if (metric.empty()) {
      for (const auto& c : s.controllers) {
        if (c.learning) {
          metric = c.name + ".steady_rms_um";
          break;
        }
      }
      if (metric.empty()) metric = s.controllers.front().name + ".steady_rms_um";
    }
    if (!opt->no_plot && !r.rows.empty()) {
      std::vector<std::string> args = {"--csv", (dir / "sweep.csv").string(), "--metric", metric};
      for (const auto& a : axes) {
        args.push_back("--axis");
        args.push_back(a.key);
      }
      io::run_plot_script("plot_sweep.py", args, dir / "sweep.png");
    }
    const double rate = r.wall_s > 0 ? static_cast<double>(r.rows.size()) / r.wall_s : 0.0;
    std::cout << "wrote " << (dir / "sweep.csv").string() << (opt->no_plot ? "" : " and sweep.png")
              << ": " << r.rows.size() << " of " << r.total << " runs in " << r.wall_s << " s ("
              << rate << " runs/s)\n";
    if (r.partial) {
      throw CliExit(130, "smlc sweep: interrupted: " + std::to_string(r.rows.size()) + " of " +
                             std::to_string(r.total) +
                             " runs finished; the table is marked partial");
    }
  });
}

}  // namespace smlc::cli
