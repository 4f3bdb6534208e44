// smlc benchmark ieej [...]: the IEEJ HDD track-following benchmark (shared/docs/IEEJ.md), every
// case for every controller, the table, summary.json, report.md and the plots.
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "smlc/benchmark/ieej.hpp"

namespace smlc::cli {

void add_benchmark_command(CLI::App& app) {
  struct Options {
    std::string name;
    std::string controllers = "baseline,smlc";
    std::string cases = "1-30";
    int revolutions = 1000;
    std::string rro_table;
    std::uint64_t seed = 1;
    int jobs = 0;
    std::string out;
    bool no_plots = false;
    bool quiet = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "benchmark",
      "A field benchmark run as one command. ieej: the IEEJ HDD track-following benchmark V1 "
      "(30 plant cases, its PID + notch baseline, the SMLC plug-in on it; docs/benchmark.md).\n"
      "Example: smlc benchmark ieej --cases 1-30 --revolutions 1000 --out ieej_out");
  cmd->add_option("name", opt->name, "the benchmark: ieej")->required();
  cmd->add_option("--controllers", opt->controllers, "comma-separated: baseline, smlc")
      ->capture_default_str();
  cmd->add_option("--cases", opt->cases, "cases, e.g. 1-30, 1,5,15 or 1-5,15")
      ->capture_default_str();
  cmd->add_option("--revolutions", opt->revolutions, "R, revolutions per case (220 PES each)")
      ->capture_default_str();
  cmd->add_option("--rro-table", opt->rro_table,
                  "the benchmark's own RRO table: .mat (variable RROSequence), .csv or .toml, "
                  "220 values in tracks (default: the built-in generator)");
  cmd->add_option("--seed", opt->seed, "seed of every random stream")->capture_default_str();
  cmd->add_option("--jobs", opt->jobs, "threads (0: all cores)")->capture_default_str();
  cmd->add_option("--out", opt->out, "output folder (summary.json, report.md, ieej.png)");
  cmd->add_flag("--no-plots", opt->no_plots, "skip the matplotlib figure");
  cmd->add_flag("--quiet", opt->quiet, "no progress on stderr");
  cmd->callback([opt] {
    if (opt->name != "ieej") {
      throw CliExit(2, "smlc benchmark: \"" + opt->name + "\": unknown benchmark (known: ieej)");
    }
    ieej::BenchmarkOptions o;
    o.controllers.clear();
    std::stringstream ss(opt->controllers);
    std::string item;
    while (std::getline(ss, item, ',')) o.controllers.push_back(item);
    o.cases = ieej::parse_cases(opt->cases);
    o.revolutions = opt->revolutions;
    o.rro_table_file = opt->rro_table;
    o.seed = opt->seed;
    o.jobs = opt->jobs;
    ieej::validate(o);
    // Bad table files are input errors (exit 2), found before anything runs or is written.
    if (!o.rro_table_file.empty()) (void)ieej::load_rro_table(o.rro_table_file);
    const bool quiet = opt->quiet;
    const ieej::BenchmarkResult r = ieej::run_benchmark(o, [quiet](int done, int total) {
      if (!quiet)
        std::cerr << "\rsmlc benchmark ieej: " << done << "/" << total << " tasks" << std::flush;
    });
    if (!quiet) std::cerr << "\n";
    std::cout << ieej::format_table(r);
    std::cout << "wall time " << r.wall_s << " s (runs in lane groups of " << r.lanes << " cases, "
              << r.isa << ")\n";
    if (!opt->out.empty()) {
      ieej::write_outputs(r, opt->out, !opt->no_plots);
      std::cout << "wrote " << opt->out << "/summary.json, report.md, rro_table.csv"
                << (opt->no_plots ? "" : ", ieej.png") << "\n";
    }
  });
}

}  // namespace smlc::cli
