// smlc run FILE [--out DIR] [--set k=v]... : one scenario (each of its [[runs]]), the results
// contract, a table.
#include <algorithm>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "commands.hpp"
#include "scenario_cli.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/learned_state.hpp"
#include "smlc/io/peer_state.hpp"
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
  std::string save_state, load_state, state_controller;
};

// What a learned-state file is tagged with: the resolved plant (a state learned on another
// plant is refused when loaded).
std::string plant_description(const scenario::Scenario& s) {
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(scenario::to_json(s));
  return "smlc scenario plant " + j["plant"].dump();
}

// --save-state / --load-state: the learning controller they apply to, the state to start from
// (read, validated and checked against the controller before the run: exit 2 when it does not
// fit) and, after the run, the state to save.
struct StateFiles {
  std::string controller;
  std::optional<io::LearnedState> start;
  std::optional<io::LearnedState> end;
  std::string note;
  std::string peer;  ///< "rc" / "afc" when the controller is a peer (io/peer_state.hpp)
  std::optional<io::PeerState> peer_start, peer_end;
};

StateFiles prepare_state_files(const std::vector<scenario::Scenario>& runs, const Options& opt) {
  StateFiles f;
  if (opt.save_state.empty() && opt.load_state.empty()) return f;
  if (runs.size() != 1 || !runs[0].run.empty()) {
    throw CliExit(2,
                  "smlc run: --save-state and --load-state take a scenario without [[runs]] (one "
                  "learned state, one run), nothing written");
  }
  const scenario::Scenario& s = runs[0];
  std::vector<std::string> learning;
  for (const auto& c : s.controllers) {
    if (c.learning) learning.push_back(c.name);
  }
  std::string names;
  for (const auto& n : learning) names += (names.empty() ? "" : ", ") + n;
  if (!opt.state_controller.empty()) {
    if (std::find(learning.begin(), learning.end(), opt.state_controller) == learning.end()) {
      throw CliExit(2, "smlc run: --state-controller " + opt.state_controller +
                           ": not a learning controller of the scenario (" +
                           (names.empty() ? std::string("it has none") : names) +
                           "), nothing written");
    }
    f.controller = opt.state_controller;
  } else if (learning.size() == 1) {
    f.controller = learning.front();
  } else {
    throw CliExit(2, "smlc run: --save-state / --load-state: the scenario has " +
                         std::to_string(learning.size()) + " learning controllers (" +
                         (names.empty() ? std::string("none") : names) +
                         "): name one with --state-controller, nothing written");
  }
  const scenario::ControllerConfig& chosen =
      *std::find_if(s.controllers.begin(), s.controllers.end(),
                    [&](const auto& c) { return c.name == f.controller; });
  f.peer = chosen.peer;
  if (!opt.load_state.empty() && chosen.is_peer()) {
    // The peer's file, checked against a controller of the same configuration before the run.
    try {
      const io::PeerState saved =
          io::parse_peer_state(io::read_text_file(opt.load_state), opt.load_state);
      const double dt = 1.0 / s.sample_rate_hz;
      if (chosen.peer == "rc") {
        RepetitiveController<double> probe;
        (void)probe.init(chosen.rc, dt);
        io::apply_peer_state(saved, probe, plant_description(s), opt.load_state);
      } else {
        AdaptiveFeedforwardController<double> probe;
        (void)probe.init(chosen.afc, dt);
        io::apply_peer_state(saved, probe, plant_description(s), opt.load_state);
      }
      f.peer_start = saved;
    } catch (const std::exception& e) {
      throw CliExit(2, std::string("smlc run: --load-state: ") + e.what() + "\nnothing written");
    }
    return f;
  }
  if (!opt.load_state.empty()) {
    const auto& cfg = chosen.smlc;
    try {
      io::LearnedState saved = io::read_learned_state_file(opt.load_state);
      scenario::LearningController probe;
      (void)probe.init(cfg, 1.0 / s.sample_rate_hz);
      f.note = io::check_compatible(saved, io::capture_learned_state(probe, plant_description(s)),
                                    opt.load_state);
      f.start = std::move(saved);
    } catch (const io::LearnedStateError& e) {
      throw CliExit(2, std::string("smlc run: --load-state: ") + e.what() + "\nnothing written");
    }
  }
  return f;
}

// One run: the prediction (its warnings before the run), the run, the results in dir (a
// staging folder), the headline table; `shown` is the folder the results end up in.
scenario::RunOutput run_one(const scenario::Scenario& s, const std::filesystem::path& dir,
                            const std::filesystem::path& shown, const Options& opt,
                            StateFiles* state = nullptr) {
  const std::string who = s.run.empty() ? "smlc run: " : "smlc run: run " + s.run + ": ";
  scenario::RunOptions ro;
  if (state && !state->controller.empty()) {
    const std::string plant = plant_description(s);
    ro.on_learning_start = [state](const std::string& name, scenario::LearningController& c) {
      if (name == state->controller && state->start)
        (void)io::apply_learned_state(*state->start, c);
    };
    ro.on_learning_end = [state, plant](const std::string& name,
                                        const scenario::LearningController& c) {
      if (name == state->controller) state->end = io::capture_learned_state(c, plant);
    };
    if (!state->note.empty()) std::cerr << who << "--load-state: " << state->note << "\n";
    const std::string source = opt.load_state;
    ro.on_rc_start = [state, plant, source](const std::string& name,
                                            RepetitiveController<double>& c) {
      if (name == state->controller && state->peer_start)
        io::apply_peer_state(*state->peer_start, c, plant, source);
    };
    ro.on_rc_end = [state, plant](const std::string& name, const RepetitiveController<double>& c) {
      if (name == state->controller) state->peer_end = io::capture_peer_state(c, plant);
    };
    ro.on_afc_start = [state, plant, source](const std::string& name,
                                             AdaptiveFeedforwardController<double>& c) {
      if (name == state->controller && state->peer_start)
        io::apply_peer_state(*state->peer_start, c, plant, source);
    };
    ro.on_afc_end = [state, plant](const std::string& name,
                                   const AdaptiveFeedforwardController<double>& c) {
      if (name == state->controller) state->peer_end = io::capture_peer_state(c, plant);
    };
  }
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
  std::cout << "wrote " << shown.string() << "/ (summary.json, timeseries.csv, psd.csv, " << s.name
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
  cmd->add_option("--save-state", opt->save_state,
                  "after the run, save the learned state of the learning controller (its "
                  "coefficients, phase clock and sliding-surface memory, checksummed; for rc*, "
                  "afc*: the RC's memory, the AFC's coefficients and clock) to FILE");
  cmd->add_option("--load-state", opt->load_state,
                  "start the learning controller from the learned state in FILE (refused, exit "
                  "2, when it is corrupt, out of range or learned with another N, dt, gains or "
                  "plant; a changed period T is carried over)");
  cmd->add_option("--state-controller", opt->state_controller,
                  "the learning controller --save-state / --load-state apply to (needed when "
                  "the scenario has several)");
  cmd->callback([opt] {
    // Every run is validated before the first one starts: a bad run writes nothing.
    const scenario::RunsLoadResult loaded = load_runs_or_exit("run", opt->file, opt->set);
    const std::vector<scenario::Scenario>& runs = loaded.scenarios;
    const std::filesystem::path dir = opt->out.empty() ? io::path_in("smlc-results", runs[0].name)
                                                       : std::filesystem::path(opt->out);
    // The results are one unit: written into a staging folder beside DIR, put in place when
    // complete (io::AtomicFolder). A DIR holding files smlc did not write is refused here,
    // before the run.
    StateFiles state = prepare_state_files(runs, *opt);
    io::AtomicFolder folder(dir);
    if (runs.size() == 1 && runs[0].run.empty()) {
      const scenario::RunOutput out = run_one(runs[0], folder.path(), dir, *opt, &state);
      folder.commit();
      if (!opt->save_state.empty()) {
        for (const auto& c : out.controllers) {
          if (c.name == state.controller && c.status == sim::RunStatus::kDiverged) {
            throw CliExit(1, "smlc run: controllers." + c.name +
                                 " diverged: its learned state is not saved to " + opt->save_state);
          }
        }
        if (!state.peer.empty()) {
          if (!state.peer_end) throw CliExit(1, "smlc run: no learned state to save (a bug)");
          io::write_file_atomic(opt->save_state, io::serialize_peer_state(*state.peer_end));
        } else {
          if (!state.end) throw CliExit(1, "smlc run: no learned state to save (a bug in smlc)");
          io::write_learned_state_file(opt->save_state, *state.end);
        }
        std::cout << "wrote the learned state of controllers." << state.controller << " to "
                  << opt->save_state << "\n";
      }
      return;
    }
    // Runs: DIR/<run>/ each with the results contract; DIR/summary.json lists them, each with
    // its overrides, its folder, its resolved config and its controllers (DESIGN.md section 6).
    std::vector<std::string> summaries;
    for (const scenario::Scenario& s : runs) {
      summaries.push_back(io::summary_json(
          run_one(s, io::path_in(folder.path(), s.run), io::path_in(dir, s.run), *opt)));
    }
    io::write_file_atomic(folder.path() / "summary.json",
                          io::runs_summary_json(loaded.runs, summaries));
    folder.commit();
    std::cout << "wrote " << dir.string() << "/summary.json (" << runs.size() << " runs)\n";
  });
}

}  // namespace smlc::cli
