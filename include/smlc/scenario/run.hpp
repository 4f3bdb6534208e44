#pragma once
#include <functional>
/// Running a validated scenario: the simulator's spec from the scenario, the convergence
/// prediction of each learning controller, the run, and the metrics of DESIGN.md sections 6-7
/// computed from the streamed record (every sample, whatever the recording decimation).
/// Real-time: no.
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "smlc/analysis/convergence.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/analysis/metrics.hpp"
#include "smlc/analysis/run_results.hpp"
#include "smlc/scenario/scenario.hpp"
#include "smlc/sim/simulation.hpp"

namespace smlc::scenario {

/// The simulator's spec of a scenario (no callback set).
[[nodiscard]] sim::SimulationSpec simulation_spec(const Scenario& s);

/// The convergence analysis inputs of a learning controller of the scenario: for the paper's
/// SMLC the plant at the controller rate with the sensor delay folded in as z^-D; for a
/// learning plug-in the learning loop G (w~ -> s) of its whole linear loop lifted exactly to
/// Ts (lifted_feedback_loop: baseline chain, filters at their rates, the plant at Ts/substeps
/// with its delays, the injection point and learning signal), feedback_states = the loop's own
/// states. Throws std::invalid_argument when the loop cannot be built.
[[nodiscard]] analysis::ConvergenceInputs convergence_inputs(const Scenario& s,
                                                             const ControllerConfig& c);

/// The discrete plant at the controller rate with the sensor delay z^-D in front of the output
/// (what the controller's loop sees).
[[nodiscard]] StateSpace loop_plant(const Scenario& s);

/// The linear part (w~ = 0, Q = 0) of a controller as a PidConfig.
[[nodiscard]] PidConfig linear_part(const ControllerConfig& c);

/// The response `which` of controller `name`'s linear loop on the scenario's plant at the
/// controller rate (for `smlc bode --scenario FILE --response ...`): plant (with the sensor
/// delay), controller C(z), loop L, sensitivity, complementary sensitivity, or the
/// input-disturbance-to-error map. Throws std::invalid_argument for an unknown name.
[[nodiscard]] StateSpace scenario_response(const Scenario& s, const std::string& name,
                                           analysis::Response which);

/// The learning controller the simulator runs.
using LearningController = SlidingModeLearningController<double, 1>;

/// Each controller's outcome (analysis/run_results.hpp: below io, which writes it).
using ControllerOutcome = analysis::ControllerOutcome;

struct RunOptions {
  bool analyze = true;  ///< predict convergence of the learning controllers
  bool psd = true;      ///< compute the spectra
  /// Optional: also called with every block the simulator streams (smlc compare's PES per
  /// period); a controller's blocks restart at tick 0 when it is run again.
  std::function<void(const sim::BlockView&)> on_block;
  /// Optional (learned-state files): called with each learning controller's name and the
  /// initialised controller before its first tick, and after its last tick.
  std::function<void(const std::string&, LearningController&)> on_learning_start;
  std::function<void(const std::string&, const LearningController&)> on_learning_end;
  /// The same for the peers' learners (rc*, afc*; io/peer_state.hpp).
  std::function<void(const std::string&, RepetitiveController<double>&)> on_rc_start;
  std::function<void(const std::string&, const RepetitiveController<double>&)> on_rc_end;
  std::function<void(const std::string&, AdaptiveFeedforwardController<double>&)> on_afc_start;
  std::function<void(const std::string&, const AdaptiveFeedforwardController<double>&)> on_afc_end;
};

struct RunOutput {
  Scenario scenario;
  analysis::RecordGeometry geometry;
  sim::SimulationResult sim;
  std::vector<ControllerOutcome> controllers;  ///< in scenario order
  std::vector<std::string> warnings;           ///< printed before the run by the CLI
  double wall_s = 0;                           ///< simulation wall time

  /// The view the results files are written from (io/results.hpp takes it, so io depends on
  /// no scenario header): what they record of the scenario, and references into this output.
  operator analysis::RunResults() const;
};

/// The prediction alone (for warnings before a run and `smlc analyze`): one outcome per
/// learning controller with `convergence` set (the peers rc*, afc*: `peer_factor`, from
/// predict_peer), and warnings for predicted divergence and for
/// an analysis that gives no verdict. `progress` (optional) receives the analysis' progress
/// lines, each prefixed with "controllers.NAME: ".
void predict_convergence(const Scenario& s, std::vector<ControllerOutcome>& out,
                         std::vector<std::string>& warnings,
                         const std::function<void(const std::string&)>& progress = {});

/// What run_scenario() does to the outcomes once every controller ran (status and metrics
/// set): a diverged controller's window metrics are null; periods_to_10pct / periods_to_1pct
/// against the first "pd..." controller's steady RMS.
void finish_outcomes(std::vector<ControllerOutcome>& outcomes);

/// Why the batched engine (batch/batch.hpp) cannot run this scenario, "" when it can: it takes
/// LTI plants without an initial state, pd/pid and smlc controllers, no [[events]] and no input
/// at the plant rate (input noise or flutter at the plant rate).
[[nodiscard]] std::string batch_refusal(const Scenario& s, const sim::SimulationSpec& spec);

struct ManyOptions {
  int threads = 1;                           ///< worker threads (>= 1)
  bool batched = true;                       ///< false: every scenario on the single simulator
  const std::atomic<bool>* stop = nullptr;   ///< polled between runs and between batches
  std::function<void(std::size_t)> on_done;  ///< scenario i finished (calls serialised)
};

struct ManyOutput {
  /// Per scenario: each controller's outcome as run_scenario(s, {analyze, no psd}) gives it
  /// (status, metrics, convergence), bit for bit; nullopt when stopped before it finished.
  /// Batched runs compute no spectrum and no repeatable / non-repeatable split.
  std::vector<std::optional<std::vector<ControllerOutcome>>> outcomes;
  /// "" for a scenario run on the batched engine; else why it ran on the single simulator.
  std::vector<std::string> single_reason;
  int lane_groups = 0;  ///< lane groups the batched engine ran (both passes)
};

/// Runs many scenarios (smlc sweep's grid): those the batched engine takes are packed into lane
/// groups (runs that share rate, length, signals, sensor, actuator and divergence rule; each
/// run its own plant, gains and seed) spread over the threads; the others run on
/// run_scenario() on the threads. Each run's divergence bound comes from its own scenario's
/// baseline as in simulate(): the baselines run in a first batch. The convergence prediction
/// of each distinct configuration (the scenario without its seed) is computed once. The results
/// do not depend on threads or on batching.
[[nodiscard]] ManyOutput run_scenarios(const std::vector<Scenario>& scenarios,
                                       const ManyOptions& options);

/// Runs the scenario. Throws std::runtime_error when the simulator refuses the spec (a bug:
/// the scenario was validated) and std::invalid_argument passes through.
[[nodiscard]] RunOutput run_scenario(const Scenario& s, const RunOptions& options = {});

}  // namespace smlc::scenario
