#pragma once
/// The simulator's high-level entry: one plant, one disturbance set, several controllers
/// compared in one run, each in its own independent copy of the closed loop (closed_loop.hpp,
/// the timing convention of DESIGN.md section 4 and docs/simulator.md). All controllers see the
/// same disturbance and the same sensor noise sample for sample.
///
///   SimulationSpec spec;            // plant, rate, duration, disturbances, sensor, controllers
///   SimulationResult r = simulate(spec);
///   r.controllers[i].trace.e_um     // recorded true error (decimated), until it diverged
///   r.controllers[i].period_rms_um  // per-period RMS computed on the fly
///
/// Random sources: the input noise and the measurement noise are WhiteNoise components of the
/// input / measurement SignalSpec, each drawing from stream `stream_id` of `seed`
/// (derive_seed(seed, stream_id), random.hpp); kInputNoiseStream and kMeasurementNoiseStream
/// are the conventional ids. The same spec gives the same bits.
/// Real-time: no (setup allocates); the loop itself never allocates (traces are reserved).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "smlc/disturbance/disturbance.hpp"
#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/repetitive.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/sim/closed_loop.hpp"

namespace smlc::sim {

inline constexpr std::uint64_t kInputNoiseStream = 1;        ///< conventional stream id
inline constexpr std::uint64_t kMeasurementNoiseStream = 2;  ///< conventional stream id

/// A nonlinear (or any) SISO plant with its own integrator, for the high-level entry. The
/// templated loop (closed_loop.hpp) takes such types directly, without this virtual interface.
class NonlinearPlant {
 public:
  virtual ~NonlinearPlant() = default;
  /// q, the measured output (um), before this tick's input.
  [[nodiscard]] virtual double output() const = 0;
  /// Advances dt seconds with the input u held (its own integrator, e.g. RK4 sub-steps).
  virtual void step(double u, double dt) = 0;
  /// Back to the initial condition.
  virtual void reset() = 0;
  /// An independent copy (one per controller loop).
  [[nodiscard]] virtual std::unique_ptr<NonlinearPlant> clone() const = 0;
};

/// The plant: a discrete state space at the plant rate (sample time = dt / substeps), SISO,
/// strictly proper (D = 0), at most 16 states; or a nonlinear plant.
struct PlantSpec {
  StateSpace discrete;                              ///< used when `nonlinear` is null
  std::shared_ptr<const NonlinearPlant> nonlinear;  ///< prototype, cloned per loop
  int substeps = 1;                                 ///< plant steps per controller sample (>= 1)
  std::vector<double> initial_state;                ///< LTI initial state (empty: zero)
};

/// Which controller a loop runs.
enum class ControllerKind : std::uint8_t {
  kPid = 0,     ///< PidController (Gamma = 0: the PD of Section 3)
  kSmlc = 1,    ///< SlidingModeLearningController
  kLti = 2,     ///< LtiController: u = -C(z) e of a chain of blocks (kernel/lti_controller.hpp)
  kPlugin = 3,  ///< LearningPlugin: the SMLC's learning on a chain's feedback
  /// PeerPlugin (kernel/peer_plugin.hpp): the repetitive controller on a chain's feedback
  kRepetitive = 4,
  kAfc = 5,  ///< PeerPlugin: adaptive feedforward cancellation on a chain's feedback
};

/// One block of a chain: discrete SISO at dt / rate_divisor (rate_divisor divides substeps).
struct ChainBlockSpec {
  StateSpace discrete;
  int rate_divisor = 1;
};

struct ControllerSpec {
  std::string name;  ///< "pd...", "smlc..." (DESIGN.md section 6), any name for kLti
  ControllerKind kind = ControllerKind::kPid;
  PidConfig pid{};                       ///< when kind == kPid
  SmlcConfig smlc{};                     ///< when kind == kSmlc or kPlugin (K unused by kPlugin)
  std::vector<ChainBlockSpec> blocks{};  ///< kLti, kPlugin: the chain C (block 0) then filters
  InjectionPoint inject = InjectionPoint::kPlantInput;  ///< kPlugin, kRepetitive, kAfc
  LearningSignal learn = LearningSignal::kSurface;      ///< kPlugin
  RepetitiveConfig rc{};                                ///< kRepetitive
  AfcConfig afc{};                                      ///< kAfc
  /// kSmlc only, optional: called with the initialised controller before its first tick (to
  /// restore a learned state), and with the controller after its last tick (to save it).
  std::function<void(SlidingModeLearningController<double, 1>&)> on_start;
  std::function<void(const SlidingModeLearningController<double, 1>&)> on_end;
  /// kRepetitive / kAfc, optional: the same for the peer's learner (its learned state).
  std::function<void(RepetitiveController<double>&)> on_rc_start;
  std::function<void(const RepetitiveController<double>&)> on_rc_end;
  std::function<void(AdaptiveFeedforwardController<double>&)> on_afc_start;
  std::function<void(const AdaptiveFeedforwardController<double>&)> on_afc_end;
};

/// Which signals to record, and how often.
struct RecordSpec {
  bool e = true;                ///< true error, um
  bool u = true;                ///< command, A
  bool w = false;               ///< learned feedforward, A
  bool s = false;               ///< sliding variable, um/s
  bool measurement = false;     ///< the measurement the controller used, um
  std::int64_t decimation = 1;  ///< record tick k when k % decimation == 0 (>= 1)
};

/// One block of a controller's values, for streaming: ticks first_tick .. first_tick + size - 1
/// (every tick, not decimated); spans are empty for signals not recorded.
struct BlockView {
  int controller = 0;
  std::int64_t first_tick = 0;
  std::span<const double> e_um, u_a, w_a, s, y_um;
  /// The position error signal PES = e + n: the true error plus every sensor-side signal of
  /// that tick (the measurement SignalSpec: runout, shaped and white sensor noise, a glitch),
  /// before the quantiser and the sensor delay (what the IEEJ benchmark's metrics use).
  std::span<const double> pes_um;
};

/// What happens at a tick (before that tick is computed).
enum class EventAction : std::uint8_t {
  kSetControllerPeriod = 0,      ///< value = new T (s), told to SMLC controllers `index` (-1 all)
  kScaleDisturbance = 1,         ///< periodic input component `index` (-1 all) x value
  kDisturbancePhaseJump = 2,     ///< periodic input component `index` (-1 all) phase += value rad
  kSetDisturbanceFrequency = 3,  ///< periodic input component `index` (-1 all) f0 = value Hz
  kMeasurementDropout = 4,       ///< the measurement is NaN for `count` ticks
  kMeasurementOutlier = 5,       ///< value um added to the measurement of this tick
  kSetActuatorLimit = 6,         ///< actuator limit = value A (0 = none), every loop
};

struct SimEvent {
  std::int64_t tick = 0;
  EventAction action = EventAction::kScaleDisturbance;
  int index = -1;
  double value = 0.0;
  std::int64_t count = 1;
};

/// Divergence detection (DESIGN.md section 4).
struct DivergenceSpec {
  double bound_um = 0.0;   ///< explicit |e| bound, um; 0 = factor x the baseline's steady peak
  double factor = 1000.0;  ///< multiple of the baseline's steady peak |e|
  /// The baseline controller: -1 = the first whose name starts with "pd", else the first kLti
  /// (none: only non-finite values are detected unless bound_um is set). The baseline runs
  /// first, with
  /// non-finite detection only, and its steady peak is max |e| over the last whole repeat
  /// windows covering at least 3 metric periods (the whole run if shorter).
  int baseline = -1;
};

struct SimulationSpec {
  PlantSpec plant;
  double sample_rate_hz = 100e3;  ///< controller rate fs
  std::int64_t ticks = 0;         ///< run length in controller samples (> 0)
  SignalSpec input_disturbance;   ///< d[k], A, added to u after the actuator limit
  SignalSpec measurement;         ///< n[k], um, added to q before quantisation (sensor noise)
  SignalSpec reference;           ///< q_d[k], um (empty: 0, track following)
  /// Added to the plant input at the plant rate fs x substeps, one value per substep (A): force
  /// noise and input-side shaped noise at the fast rate (its own generator at that rate, seeded
  /// with `seed`; empty: nothing, and the loop runs as without it, bit for bit).
  SignalSpec fast_input;
  SensorConfig sensor{};
  ActuatorConfig actuator{};
  std::vector<ControllerSpec> controllers;
  RecordSpec record{};
  /// The period of the per-period metrics: 0 = 1/f0 of the first periodic input component
  /// (the disturbance period, not the controller's T); no periodic input and 0: no per-period
  /// statistics.
  double metrics_period_s = 0.0;
  DivergenceSpec divergence{};
  std::vector<SimEvent> events;  ///< any order; applied in tick order (stable)
  std::uint64_t seed = 0;
  /// Per-block streaming (called after each block for each running controller). Optional.
  std::function<void(const BlockView&)> on_block;
};

/// Traces of one controller, decimated: sample i is tick i * decimation.
struct Trace {
  std::vector<double> e_um, u_a, w_a, s, y_um;
};

enum class RunStatus : std::uint8_t { kOk = 0, kDiverged = 1 };
constexpr const char* to_string(RunStatus s) noexcept {
  return s == RunStatus::kOk ? "ok" : "diverged";
}

struct ControllerResult {
  std::string name;
  ControllerKind kind = ControllerKind::kPid;
  RunStatus status = RunStatus::kOk;
  std::optional<double> diverged_at_s;  ///< t of the first diverged tick
  DivergenceCause diverged_cause = DivergenceCause::kNone;
  std::int64_t ticks_completed = 0;  ///< valid ticks (= spec.ticks when ok)
  Trace trace;
  /// Complete metric periods only (period j = ticks ceil((j-1) fs T) <= k < ceil(j fs T)):
  std::vector<double> period_rms_um;           ///< RMS of the true error
  std::vector<double> period_peak_to_peak_um;  ///< max - min of the true error
  std::vector<double> period_peak_abs_um;      ///< max |e|
  std::vector<double> period_u_rms_a;          ///< RMS of the command
  double u_rms_a = 0;                          ///< over all completed ticks
  double u_peak_a = 0;                         ///< max |u| over all completed ticks
  std::int64_t nonfinite_measurements = 0;
  std::int64_t saturated_ticks = 0;
};

struct SimulationResult {
  double sample_time_s = 0;
  std::int64_t ticks = 0;
  double metrics_period_s = 0;  ///< 0 when no per-period statistics
  std::int64_t decimation = 1;
  std::vector<double> time_s;      ///< recorded tick times (k dt), the longest trace
  double divergence_bound_um = 0;  ///< as applied (inf: non-finite detection only)
  std::vector<ControllerResult> controllers;
};

/// Every problem with a spec at once (messages name the field, the value, the rule).
[[nodiscard]] std::vector<std::string> find_simulation_problems(const SimulationSpec& spec);

/// Runs the simulation. Throws std::invalid_argument listing every problem of the spec.
[[nodiscard]] SimulationResult simulate(const SimulationSpec& spec);

/// Sets up a plant of the harness from a discrete SISO system: the dense stepper, then the
/// modal one when smlc::modal_form() finds and verifies a block-diagonal form (the default of
/// every LTI loop the simulator, the batched engine and the faults rig run, so that they agree
/// bit for bit). Returns false when the system does not fit the dense stepper.
/// `prefer_modal = false` keeps the dense stepper (the convergence analysis, which sets and
/// reads the state in the original coordinates every period).
bool init_lti_plant(LtiPlant<16>& plant, const StateSpace& sys, bool prefer_modal = true);

/// Ticks of the first sample of metric period j (0-based) for rate fs and period T:
/// ceil(j fs T), exactly in integers when fs T = P/Q with Q <= 1000.
[[nodiscard]] std::int64_t period_start_tick(double sample_rate_hz, double period_s,
                                             std::int64_t j);

/// The period of the per-period metrics simulate() uses (SimulationResult::metrics_period_s):
/// spec.metrics_period_s, or 1/f0 of the first periodic input component, or 0.
[[nodiscard]] double metrics_period(const SimulationSpec& spec);

/// The index of the baseline controller simulate() uses (DivergenceSpec::baseline, -1 resolved:
/// the first "pd..." controller, else the first kLti), or -1 when there is none.
[[nodiscard]] int resolve_baseline(const SimulationSpec& spec);

/// The baseline's steady peak |e| (DivergenceSpec::baseline's rule), streamed: max |e| over
/// the last whole repeat windows covering at least 3 metric periods (complete periods only), or
/// over the second half of the run when there is no metric period or no complete period.
/// simulate() uses it for its baseline; the batched sweep feeds it the same samples.
class SteadyPeak {
 public:
  SteadyPeak() = default;
  /// fs, the metric period (0: none) and the run's length in ticks.
  SteadyPeak(double sample_rate_hz, double period_s, std::int64_t ticks);
  /// The true error of ticks first_tick .. first_tick + e.size() - 1, in order.
  void add(std::int64_t first_tick, std::span<const double> e_um) noexcept;
  /// The peak once ticks_done ticks were added.
  [[nodiscard]] double finish(std::int64_t ticks_done) const;

 private:
  double fs_ = 0, period_s_ = 0;
  std::int64_t tail_from_ = 0, j_ = 0, next_ = 0, count_ = 0;
  double current_ = 0, tail_ = 0;
  std::vector<double> peaks_;  // max |e| of each complete period
};

}  // namespace smlc::sim
