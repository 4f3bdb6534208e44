#pragma once
/// The paper's study as scenarios (DESIGN.md sections 5 and 6): reading the scenario files of
/// scenarios/ (one per figure), running them (in parallel over the machine's cores), and
/// writing DIR/<scenario>/ in the results contract.
///
/// Multi-run scenarios. A paper scenario file is a scenario (docs/scenario.md) followed by an
/// optional list of runs, each the base scenario plus `--set`-style overrides:
///
///   ... the scenario's keys ...
///   [[runs]]
///   name = "f0_5hz"
///   set = ["disturbance.f0_hz=5", "controllers.smlc.N=20"]
///
/// The `[[runs]]` tables come last (everything before the first `[[runs]]` line is the base,
/// loaded by scenario::load_scenario_text with each run's overrides, so messages keep the
/// file's line numbers). A file without runs is one run named after the scenario.
/// Real-time: no.
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace smlc::reproduce {

/// The paper's scenarios, in report order.
[[nodiscard]] const std::vector<std::string>& paper_scenario_ids();

/// One run of a paper scenario: the base plus overrides ("key=value").
struct RunDefinition {
  std::string name;
  std::vector<std::string> overrides;
};

/// A paper scenario file split into its base text and its runs.
struct PaperScenarioFile {
  std::string id;  ///< the file's stem (fig5, ...)
  std::filesystem::path path;
  std::string base_text;  ///< the scenario part (before the first [[runs]])
  std::vector<RunDefinition> runs;
  bool has_runs = false;  ///< false: one implicit run named `id`
};

/// Reads and splits a paper scenario file. Throws std::invalid_argument naming the file, the
/// key and the rule (a runs entry without a name or with a non-string `set`, a duplicate name,
/// a top-level key after [[runs]]).
[[nodiscard]] PaperScenarioFile read_paper_scenario(const std::filesystem::path& file);

/// Loads one run (base + overrides). Never throws for bad input: see LoadResult.
[[nodiscard]] scenario::LoadResult load_run(const PaperScenarioFile& f, const RunDefinition& r);

/// The outcome of one run.
struct RunResult {
  std::string name;
  std::vector<std::string> overrides;
  scenario::RunOutput output;
  /// Set when the run needs allow_undersampled_basis: what validation says without it.
  std::optional<std::string> refused_without_allow;
  /// Margins of the `pd` baseline's loop L = C P (P = scenario::loop_plant(): the plant with
  /// the sensor delay, counted once): stability_margins' gain margin, peak sensitivity and the
  /// 0 dB crossings. Its phase_margin_deg is signed (180 + the phase at a crossing); the phase
  /// margins that matter are `pd_crossing_margins` below.
  std::optional<StabilityMargins> pd_margins;
  /// Per 0 dB crossing (ascending frequency): the phase of L there, deg in (-180, 180], and the
  /// phase margin as the distance of that phase to -180 deg + 360 k, in [0, 180].
  struct Crossing {
    double frequency_hz = 0;
    double phase_deg = 0;
    double margin_deg = 0;
  };
  std::vector<Crossing> pd_crossing_margins;
  double pd_first_crossing_phase_margin_deg = 0;  ///< margin_deg at the first (lowest) crossing
  double pd_phase_margin_deg = 0;                 ///< the smallest margin_deg over the crossings
  double pd_phase_margin_hz = 0;                  ///< the crossing where it is taken
  /// Scenarios whose claims need every sample (fig7): each controller's true error e at every
  /// tick, kept in memory by a second run at decimation 1 (not written; the traces written stay
  /// decimated). Empty for the other scenarios.
  std::map<std::string, std::vector<double>> full_error_um;
  /// Set when this run is another run's (resolved configurations equal apart from the name,
  /// and from the seed when no noise is drawn: the deterministic simulation gives the same
  /// bytes): that run's folder relative to DIR
  /// ("fig5", "fig12/io_delay_0"), which holds the traces; they are not written again.
  std::string reused_from;
};

/// The convergence prediction of every learning controller of a run (analyze_convergence with
/// a 2000-point phase scan, refined by root finding as with the default grid), stored in
/// `output.controllers[i].convergence`, with a warning per predicted divergence.
void predict_run(scenario::RunOutput& output);

/// The distance of a phase (deg) to the nearest -180 + 360 k, in [0, 180]: the phase margin at
/// a 0 dB crossing where the loop's phase is phase_deg (a phase of +90 = -270 is 90 deg away).
[[nodiscard]] double phase_distance_to_minus_180_deg(double phase_deg);

/// The PD baseline's margins (see RunResult); nullopt without a controller named `pd`.
void pd_loop_margins(const scenario::Scenario& s, RunResult& r);

/// The outcome of one paper scenario.
struct ScenarioResult {
  std::string id;
  std::filesystem::path file;
  bool has_runs = false;
  std::vector<RunResult> runs;
  std::vector<std::string> warnings;  ///< load warnings and predicted divergences
  double wall_s = 0;                  ///< summed over the runs (thread time)
  /// Set when the (single) run is another scenario's (fig6 reuses fig5's): its traces are not
  /// written again (DIR/<id>/summary.json names the folder that holds them).
  std::string reused_from;
  /// fig2to4: the basis tables (CSV text) instead of a simulation.
  std::string basis_shape_csv, basis_approx_csv, basis_kernel_csv, basis_regressor_csv;
};

/// Finds a run by name (nullptr if absent).
[[nodiscard]] const RunResult* find_run(const ScenarioResult& s, const std::string& name);
/// Finds a controller's outcome in a run (nullptr if absent).
[[nodiscard]] const scenario::ControllerOutcome* find_controller(const RunResult& r,
                                                                 const std::string& name);

/// The basis tables of Figs. 2-4 for a learning controller (computed with the kernel's own
/// regressor()): see ScenarioResult. `points` samples per period.
void basis_tables(const scenario::Scenario& s, ScenarioResult& out, int points = 1001);

struct ReproduceOptions {
  std::filesystem::path scenarios_dir;  ///< where fig5.toml ... live
  std::vector<std::string> only;        ///< empty: every paper scenario
  int jobs = 0;                         ///< threads (0: hardware concurrency, at least 1)
  /// Called (from worker threads, serialised) after each run: "fig8/f0_5hz", wall time.
  std::function<void(const std::string&, double)> progress;
  /// Called (from worker threads, serialised) as soon as a scenario is complete (all its runs,
  /// its warnings) and every scenario it reuses runs from has been reported: so a caller can
  /// write its results and start its plots while the other runs go on. Reported in an order
  /// that depends on the threads; the returned results are in report order.
  std::function<void(const ScenarioResult&)> scenario_done;
  /// Called once every selected file is read and valid, before the first run starts.
  std::function<void()> runs_start;
};

/// Whether the claims of paper scenario `id` read RunResult::full_error_um (fig7).
[[nodiscard]] bool needs_full_error(const std::string& id);

/// Runs the selected paper scenarios. Runs of all scenarios share one pool of threads; a run
/// whose resolved configuration equals an earlier selected run's (apart from the name, and the
/// seed when no noise is drawn: fig6's is fig5's, two of fig13's are fig12's) is not simulated
/// again but copied (RunResult:: reused_from). Throws std::invalid_argument when a file is missing
/// or invalid (every problem named), or when `only` names an unknown scenario.
[[nodiscard]] std::vector<ScenarioResult> run_paper_scenarios(const ReproduceOptions& options);

/// Loads and runs one paper scenario (serially): what the paper tests call.
[[nodiscard]] ScenarioResult run_paper_scenario(const std::filesystem::path& file);

/// Significant digits of the numbers in the traces reproduce writes (timeseries.csv, psd.csv):
/// 9, a float's full precision, within a relative 5e-9 of the double (far below the 0.1 um
/// encoder step and every tolerance); every reported number (summary.json, claims) comes from
/// the full-precision values. `smlc run` writes the shortest round-trip form instead.
inline constexpr int kTraceSignificantDigits = 9;

/// The CSV text with every number cell rounded to `significant_digits` (a cell already that
/// short, an empty cell, a non-number and the header line are kept as they are).
[[nodiscard]] std::string round_csv_numbers(std::string_view csv, int significant_digits);

/// Writes DIR/<id>/: summary.json (with `runs` for a multi-run scenario), and per run
/// timeseries.csv and psd.csv (numbers to kTraceSignificantDigits) (in DIR/<id>/ for a single run,
/// DIR/<id>/<run>/ otherwise); a reused run's are not written again: its summary entry names them
/// (`timeseries_csv`, `psd_csv`, relative to the folder of the summary.json). fig2to4: the basis
/// CSVs. Throws std::runtime_error naming the file on failure.
void write_scenario_results(const ScenarioResult& s, const std::filesystem::path& dir);

}  // namespace smlc::reproduce

namespace smlc::reproduce {

/// A pool of long-lived Python processes (`/usr/bin/python3 scripts/plot_paper.py --serve DIR`,
/// matplotlib) drawing the PNG plots of the scenarios submitted to it: each process imports
/// matplotlib once and draws figure after figure, the next figure going to whichever process
/// is free, so the plots of one scenario are drawn while other scenarios still run. Each PNG is
/// written to a temporary name and renamed (a failed figure leaves no half-written file).
class PlotBatch {
 public:
  /// Starts `processes` (at least 1) Python processes for DIR. `drawn` (optional) is called,
  /// serialised, from the batch's threads after each scenario's figures: its id, and whether
  /// they were drawn.
  PlotBatch(std::filesystem::path dir, int processes,
            std::function<void(const std::string&, bool)> drawn = {});
  PlotBatch(const PlotBatch&) = delete;
  PlotBatch& operator=(const PlotBatch&) = delete;
  /// Ends the processes (without reporting errors: call finish() for that).
  ~PlotBatch();
  /// Queues the figures of scenario `id` (DIR/<id>/ must be complete). Thread-safe.
  void submit(const std::string& id);
  /// Waits until every submitted figure is drawn and the processes ended. Throws
  /// std::runtime_error with the script's messages when a figure or a process failed.
  void finish();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// Renders the PNG plots of the given scenarios from DIR with a PlotBatch of `processes`
/// processes. Throws std::runtime_error with the script's output when a figure fails.
void render_plots(const std::filesystem::path& dir, const std::vector<std::string>& ids,
                  int processes = 2);

}  // namespace smlc::reproduce
