// smlc sweep FILE --vary key=start:stop:count[:log] ... [--jobs N]: a grid of runs in parallel.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "mpi_world.hpp"
#include "scenario_cli.hpp"
#include "signals.hpp"
#include "smlc/batch/batch.hpp"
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
    bool no_batch = false;
  };
  auto opt = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "sweep",
      "Run a grid of a scenario in parallel: one CSV table (varied values + headline metrics) "
      "and one PNG plot of a metric. Run i has the seed derive_seed(seed, i): the table does "
      "not depend on --jobs; --vary seed=1:64 gives run i the seed value instead (Monte Carlo). "
      "Runs the batched engine takes (LTI plant, pd/pid and smlc controllers, no events, no "
      "plant-rate input) are packed 8 to a lane group and the groups spread over the --jobs "
      "threads; the others run on the single simulator (stated); the table's bytes are the "
      "same either way. Ctrl-C keeps the finished rows and marks the table partial (exit "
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
  cmd->add_flag("--no-batch", opt->no_batch,
                "run every point on the single simulator (the same table, slower)");
  cmd->callback([opt, metric_opt] {
    std::vector<scenario::SweepAxis> axes;
    try {
      for (const auto& v : opt->vary) axes.push_back(scenario::parse_axis(v));
      scenario::check_axes(axes, opt->set);
    } catch (const std::invalid_argument& e) {
      throw CliExit(2, std::string("smlc sweep: ") + e.what());
    }
    // The batched loop's version asked for by the environment (docs/scenario.md), checked
    // before any run rather than by the first batch.
    if (const char* isa = std::getenv("SMLC_BATCH_ISA");
        !opt->no_batch && isa != nullptr && *isa != '\0' && !batch::batch_isa_supported(isa)) {
      throw CliExit(2, std::string("smlc sweep: SMLC_BATCH_ISA = '") + isa +
                           "': not a version of the batched loop this machine runs (one of "
                           "avx512f, avx2, x86-64, up to its own: " +
                           batch::batch_isa() + "), nothing written");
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
    // Under mpirun / srun: this process runs its rank's block of the grid; rank 0 gathers the
    // rows in grid order and writes what a single process writes.
    const MpiWorld* world = MpiWorld::current();
    if (world && world->launched() > 1 && !world->started()) {
      throw CliExit(2, "smlc sweep: launched as one of " + std::to_string(world->launched()) +
                           " MPI processes, but this smlc was built without MPI (SMLC_WITH_MPI): "
                           "each would run the whole grid and write the same files; install "
                           "libopenmpi-dev and rebuild, or run it without mpirun");
    }
    const int ranks = world && world->started() ? world->size() : 1;
    const int rank = world && world->started() ? world->rank() : 0;
    const bool tty = ::isatty(2) != 0 && rank == 0;
    g_stop.store(false);
    set_soft_interrupt(&g_stop);  // the first Ctrl-C keeps the finished rows
    scenario::SweepResult r;
    std::string failure;  // a runtime failure of this rank (MPI: the other ranks' rows are kept)
    try {
      // A rank's failure, injected for the tests of the MPI split (docs/cluster.md).
      if (const char* f = std::getenv("SMLC_FAULT_RANK"); f && ranks > 1 && std::atoi(f) == rank) {
        throw std::runtime_error("a failure injected by SMLC_FAULT_RANK=" + std::string(f));
      }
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
          lo.text, !opt->no_batch, rank, ranks);
    } catch (const std::invalid_argument& e) {
      set_soft_interrupt(nullptr);
      throw CliExit(2, std::string("smlc sweep: invalid grid: ") + e.what());
    } catch (const std::exception& e) {
      if (ranks == 1) {
        set_soft_interrupt(nullptr);
        throw;
      }
      failure = e.what();
    }
    set_soft_interrupt(nullptr);
    std::string table;
    std::int64_t finished = static_cast<std::int64_t>(r.rows.size());
    std::vector<std::string> failed;  // "rank k (runs a to b): why"
    bool interrupted = r.partial;
    if (ranks == 1) {
      table = scenario::sweep_csv(r);
    } else {
      // Every rank's block (run_sweep's rule) from the grid's size; the header from the
      // scenario (run_sweep's, also when this rank failed before making it).
      std::int64_t total = 1;
      for (const auto& a : axes) total *= a.count;
      r.total = total;
      r.header = scenario::sweep_header(axes, scenario::metric_columns(s, false));
      const std::int64_t first = total * rank / ranks, last = total * (rank + 1) / ranks;
      for (char& c : failure) {
        if (c == '\n' || c == '\t') c = ' ';
      }
      const std::string state = !failure.empty() ? "failed" : (r.partial ? "partial" : "ok");
      std::string mine = state + " " + std::to_string(first) + " " + std::to_string(last) + " " +
                         std::to_string(r.batched) + " " + std::to_string(r.single) + " " +
                         std::to_string(r.lane_groups) + "\t" + failure + "\n";
      if (failure.empty()) mine += scenario::sweep_rows_csv(r);
      const std::vector<std::string> all = world->gather(mine);
      if (rank != 0) {
        if (!failure.empty()) throw CliExit(1, "");  // rank 0 reports it with its runs
        return;
      }
      // Rank 0: the blocks in rank order are the rows in grid order.
      table = scenario::sweep_header_csv(r);
      finished = 0;
      r.batched = r.single = 0;
      r.lane_groups = 0;
      for (std::size_t k = 0; k < all.size(); ++k) {
        const std::string& text = all[k];
        const std::size_t eol = text.find('\n');
        const std::string head = text.substr(0, eol);
        const std::size_t tab = head.find('\t');
        std::istringstream in(head.substr(0, tab));
        std::string st;
        std::int64_t a = 0, b = 0, nb = 0, ns = 0;
        int groups = 0;
        in >> st >> a >> b >> nb >> ns >> groups;
        r.batched += nb;
        r.single += ns;
        r.lane_groups += groups;
        if (st == "failed") {
          failed.push_back("rank " + std::to_string(k) + " (runs " + std::to_string(a) + " to " +
                           std::to_string(b - 1) + "): " + head.substr(tab + 1));
          continue;
        }
        if (st == "partial") interrupted = true;
        const std::string rows = text.substr(eol + 1);
        finished += std::count(rows.begin(), rows.end(), '\n');
        table += rows;
      }
      if (!failed.empty()) {
        std::string why;
        for (const auto& f : failed) why += (why.empty() ? "" : "; ") + f;
        table += scenario::sweep_partial_line(finished, total, why);
      } else if (interrupted) {
        table += scenario::sweep_partial_line(finished, total, "interrupted");
      }
    }
    const std::filesystem::path dir = opt->out.empty()
                                          ? io::path_in("smlc-results", s.name, "-sweep")
                                          : std::filesystem::path(opt->out);
    io::ensure_directory(dir);
    io::write_file_atomic(dir / "sweep.csv", table);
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
    if (!opt->no_plot && finished > 0) {
      std::vector<std::string> args = {"--csv", (dir / "sweep.csv").string(), "--metric", metric};
      for (const auto& a : axes) {
        args.push_back("--axis");
        args.push_back(a.key);
      }
      io::run_plot_script("plot_sweep.py", args, dir / "sweep.png");
    }
    const double rate = r.wall_s > 0 ? static_cast<double>(finished) / r.wall_s : 0.0;
    std::cout << "wrote " << (dir / "sweep.csv").string() << (opt->no_plot ? "" : " and sweep.png")
              << ": " << finished << " of " << r.total << " runs in " << r.wall_s << " s (" << rate
              << " runs/s"
              << (ranks > 1 ? ", rank 0's time; " + std::to_string(ranks) + " MPI ranks"
                            : std::string())
              << ")\n";
    if (r.batched > 0) {
      std::cout << r.batched << " runs on the batched engine (" << r.lane_groups
                << " lane groups of " << batch::batch_lanes() << ", " << batch::batch_isa()
                << ")\n";
    }
    if (r.single > 0) {
      std::cout << r.single << " runs on the single simulator: " << r.single_reason << "\n";
    }
    if (!failed.empty()) {
      std::string why;
      for (const auto& f : failed) why += "\n  " + f;
      throw CliExit(1, "smlc sweep: failure: " + std::to_string(failed.size()) +
                           " MPI rank(s) failed; their runs are missing from the table (marked "
                           "partial), the other ranks' rows are kept:" +
                           why);
    }
    if (interrupted) {
      throw CliExit(130, "smlc sweep: interrupted: " + std::to_string(finished) + " of " +
                             std::to_string(r.total) +
                             " runs finished; the table is marked partial");
    }
  });
}

}  // namespace smlc::cli
