#pragma once
/// Scenario files -> a validated, fully resolved configuration (DESIGN.md section 6).
///
/// One key table (keys.hpp, documented in docs/scenario.md) serves the TOML scenario file,
/// `--set key=value` on the command line and the `config` written to summary.json; a resolved
/// configuration (to_json / to_toml) reruns as a scenario and gives the same bytes.
/// Precedence: defaults < file < --set, for any key.
///
/// Validation reports every problem at once, each with the file (and line:column when the key
/// came from a file), the dotted key, the value at full precision and the rule with its unit.
/// Real-time: no.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "smlc/analysis/run_results.hpp"
#include "smlc/control/problem.hpp"
#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/repetitive.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"

namespace smlc::scenario {

/// A problem with its origin: "file:line:column: key = value: rule" (line 0: no position).
struct ScenarioProblem {
  Problem problem;
  std::string file;  ///< the scenario file, "--set", or a plant file
  int line = 0;      ///< 1-based, 0 = unknown
  int column = 0;
  std::string run{};  ///< the [[runs]] entry it belongs to ("" = the file itself)
  [[nodiscard]] bool is_error() const noexcept {
    return problem.severity == Problem::Severity::kError;
  }
  [[nodiscard]] std::string to_string() const;
};

/// The plant of a scenario (keys plant.*).
struct PlantConfig {
  std::string type = "vcm";  ///< vcm | ss | tf | file | ieej_v1
  VcmParameters vcm{};       ///< type vcm: Table 1, with overrides; vcm.delay_s as configured
  std::string delay_convention = "table1";  ///< vcm: table1 (88 us literal) | transport
  DelayModel delay_model = DelayModel::kPade;
  int pade_order = 3;
  double delay_s = 0;  ///< the input delay applied (after the convention), s
  Matrix a, b, c, d;   ///< type ss (or file with A, B, C, D)
  Vector num, den;     ///< type tf (or file with num, den), highest power first
  double dt_s = 0;     ///< ss/tf: 0 = continuous (discretised by ZOH), else = 1/fs
  std::string file;    ///< type file: absolute path of the plant file
  int substeps = 1;    ///< plant steps per controller sample (plant rate = fs x substeps)
  int ieej_case = 1;   ///< type ieej_v1: the benchmark's case, 1..30 (key plant.case)
};

/// The disturbances (keys disturbance.*): Eq. (23) generalised, white input noise, runout.
struct DisturbanceConfig {
  double f0_hz = 60.0;    ///< fundamental, Hz (the period of the metrics)
  double bias_a = 0.001;  ///< Eq. (23): 0.01 x 0.1 A
  std::vector<int> harmonic_orders{1, 2, 4};
  std::vector<double> harmonic_amplitudes_a{0.01, 0.005, 0.0025};
  std::vector<double> harmonic_phases_rad{0, 0, 0};
  double input_noise_std_a = 0;  ///< white noise on the input, A (standard deviation)
  /// The white input noise is drawn at the plant rate (one value per substep, the standard
  /// deviation per plant sample) instead of once per controller sample.
  bool input_noise_at_plant_rate = false;
  std::vector<double> rro_um;  ///< repeatable runout of the track over one period, um
};

/// Runout at the sensor (keys runout.*): harmonics of the rotation (the disturbance's f0) and a
/// table of one value per sector (per sample), added to the measurement and the PES.
struct RunoutConfig {
  std::vector<int> harmonic_orders;            ///< multiples of disturbance.f0_hz
  std::vector<double> harmonic_amplitudes_um;  ///< peak amplitude of each, um
  std::vector<double> harmonic_phases_rad;     ///< resolved (drawn from the seed if random)
  bool random_phases = false;                  ///< phases drawn from stream kRunoutPhaseStream
  std::vector<double> table_um;                ///< resolved: one value per sector, scaled, um
  std::string table_file;                      ///< absolute path of the table's file ("": inline)
  std::string table_variable = "RROSequence";  ///< the .mat variable / TOML key of the table
  double table_scale = 1.0;                    ///< factor applied to the file's values
  [[nodiscard]] bool empty() const noexcept { return harmonic_orders.empty() && table_um.empty(); }
};

/// Shaped noise (keys flutter.*): white noise through a sum of resonant filters.
struct FlutterConfig {
  std::string location = "sensor";  ///< sensor (um, at fs) | input (A, at the plant rate)
  std::vector<double> frequencies_hz, damping, gains;
  [[nodiscard]] bool empty() const noexcept { return frequencies_hz.empty(); }
};

/// The repeatable / non-repeatable metrics' discard and units (keys metrics.*).
struct MetricsConfig {
  std::optional<double> discard_s;   ///< none: the last half of the run in whole windows
  std::string position_unit = "um";  ///< um | track: the unit the split is reported in
  double track_pitch_um = 0;         ///< > 0: also reported in % of the track pitch
  [[nodiscard]] bool is_default() const noexcept {
    return !discard_s && position_unit == "um" && track_pitch_um == 0;
  }
};

/// Stream id of the runout's random phases (derive_seed(seed, id)).
inline constexpr std::uint64_t kRunoutPhaseStream = 3;
/// Stream id of flutter filter i: kFlutterStreamBase + i.
inline constexpr std::uint64_t kFlutterStreamBase = 16;

struct SensorConfigS {
  double noise_std_um = 0;     ///< white measurement noise, um (standard deviation)
  double quantization_um = 0;  ///< resolution, um (0 = none)
  int delay_samples = 0;       ///< whole-sample measurement delay
};

/// At most this many blocks in an lti controller's chain (its own block and its filters).
inline constexpr int kMaxChainBlocks = 8;
/// A block's rate is at most this multiple of the controller's (issue 12: M up to 8).
inline constexpr int kMaxBlockRateDivisor = 8;

/// One feedback block (docs/controller.md): an lti controller's own block (keys
/// controllers.<lti>.*) or a [blocks.<name>] table. Continuous designs are discretised at the
/// block's own sample time 1/rate_hz by `method`.
struct BlockConfig {
  std::string name;    ///< the [blocks.<name>] name, or the controller's for its own block
  std::string key;     ///< the key prefix messages use: "blocks.n1" or "controllers.pid"
  std::string design;  ///< ss | tf | file | gain | pid | notch | peak | lead_lag | lowpass
  Matrix a, b, c, d;   ///< ss (or file with A, B, C, D)
  Vector num, den;     ///< tf (or file with num, den), highest power first
  double dt_s = 0;     ///< ss, tf, file: 0 = continuous, else = 1/rate_hz
  std::string file;    ///< file: absolute path (.toml, .json, .mat)
  double k = 1;        ///< gain
  double kp = 0, ki = 0, kd = 0, tf_s = 0;              ///< pid
  double frequency_hz = 0, zeta_num = 0, zeta_den = 0;  ///< notch (peak: frequency_hz)
  double zeta = M_SQRT1_2;                              ///< peak, lowpass (order 2)
  double gain = 1;                                      ///< peak, lead_lag
  double zero_hz = 0, pole_hz = 0;                      ///< lead_lag
  double cutoff_hz = 0;                                 ///< lowpass
  int order = 1;                                        ///< lowpass
  std::string method = "tustin";                        ///< zoh | tustin | matched
  double prewarp_hz = 0;                                ///< resolved (tustin only)
  double rate_hz = 0;                                   ///< resolved: the block's own rate
  int rate_divisor = 1;                                 ///< rate_hz / sample_rate_hz
};

struct ControllerConfig {
  /// "pd..." (baseline), "smlc..." (learning), "rc..." / "afc..." (the peers: learning
  /// plug-ins, load_peers.cpp), else an lti controller
  std::string name;
  bool learning = false;
  PidConfig pid{};                   ///< baseline: K, Lambda, Gamma, u_limit_a
  SmlcConfig smlc{};                 ///< learning: every key; sp_s resolved
  std::string type;                  ///< "" (the built-in pd* / smlc*) or "lti"
  BlockConfig block;                 ///< lti: its own block (block 0 of its chain)
  std::vector<std::string> filters;  ///< lti: [blocks.<name>] names after block 0, in order
  /// smlc*: the learning plug-in on an lti controller's C(z) ("" = the paper's -K s).
  std::string feedback;
  std::string learn_from = "surface";  ///< surface | feedback
  std::string inject = "plant_input";  ///< plant_input | before_filters
  /// The peers (docs/controllers.md): "rc" (rc*) or "afc" (afc*), "" otherwise. A peer is a
  /// learning plug-in (learning, feedback set); its gains are below, resolved (tuned by its
  /// own analysis when not given: target_factor per period).
  std::string peer;
  RepetitiveConfig rc{};
  AfcConfig afc{};
  double target_factor = 0.5;  ///< the tuning's per-period target (rc*, afc*; smlc* if tune_kl)
  /// smlc* with target_factor given: K_L was tuned by its own analysis (resolve_smlc_gain).
  bool tune_kl = false;
  [[nodiscard]] bool is_peer() const noexcept { return !peer.empty(); }
  [[nodiscard]] bool is_lti() const noexcept { return type == "lti"; }
  [[nodiscard]] bool is_plugin() const noexcept { return learning && !feedback.empty(); }
};

struct RecordConfig {
  std::vector<std::string> signals{"e", "u", "w"};  ///< of e, u, w, s, y
  std::int64_t decimation = 1;
};

/// One [[events]] entry: a change applied before the tick it falls on (the simulator's
/// SimEvent; docs/scenario.md lists the kinds and their keys). Real-time: no.
struct EventConfig {
  /// sensor_dropout | measurement_glitch | actuator_limit | disturbance_scale |
  /// disturbance_phase_jump | disturbance_frequency | controller_period
  std::string kind;
  std::optional<double> time_s;        ///< when, in seconds ...
  std::optional<double> time_periods;  ///< ... or in disturbance periods 1/f0 (one is given)
  std::int64_t tick = 0;               ///< resolved: the first tick at or after the time
  std::int64_t samples = 1;            ///< sensor_dropout: NaN measurements, samples
  double value = 0;        ///< size_um | limit_a | factor | phase_rad | f0_hz | period_s by kind
  std::string controller;  ///< controller_period: one learning controller ("" = all)
};

/// The parameter key of an event kind ("samples" for sensor_dropout, "size_um" for
/// measurement_glitch, ...); "" for an unknown kind.
[[nodiscard]] std::string_view event_value_key(std::string_view kind) noexcept;

/// One [[runs]] entry: the scenario with the `set` overrides ("key=value", as --set) applied
/// (defined in analysis/run_results.hpp, below io, which writes it).
using RunSpec = analysis::RunSpec;

/// A fully resolved, validated scenario.
struct Scenario {
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  double sample_rate_hz = 100e3;
  double duration_s = 0;                   ///< resolved
  std::optional<double> duration_periods;  ///< when the duration was given in periods
  bool allow_undersampled_basis = false;
  double divergence_bound_factor = 1000;
  double divergence_bound_um = 0;
  PlantConfig plant;
  DisturbanceConfig disturbance;
  SensorConfigS sensor;
  RunoutConfig runout;
  FlutterConfig flutter;
  MetricsConfig metrics;
  double actuator_saturation_a = 0;
  std::vector<ControllerConfig> controllers;  ///< in name order
  std::vector<BlockConfig> blocks;            ///< [blocks.<name>], in name order
  RecordConfig record;
  std::vector<EventConfig> events;  ///< [[events]], in file order
  std::vector<RunSpec> runs;        ///< [[runs]] (empty: the file is one run)
  std::string run;                  ///< the [[runs]] entry this is ("" = the file itself)
  std::string source_file;          ///< the file it was read from ("" for none)

  [[nodiscard]] double period_s() const noexcept { return 1.0 / disturbance.f0_hz; }
  [[nodiscard]] double sample_time_s() const noexcept { return 1.0 / sample_rate_hz; }
  [[nodiscard]] std::int64_t ticks() const noexcept;
  /// The disturbance harmonic frequencies (order x f0), Hz.
  [[nodiscard]] std::vector<double> harmonic_frequencies_hz() const;
};

/// Result of loading: the scenario when there is no error, and every problem (errors and
/// warnings) in the order found.
struct LoadResult {
  std::optional<Scenario> scenario;
  std::vector<ScenarioProblem> problems;
  [[nodiscard]] bool ok() const noexcept { return scenario.has_value(); }
  [[nodiscard]] std::string problems_text() const;  ///< one per line
};

/// Options of loading.
struct LoadOptions {
  std::vector<std::string> overrides;  ///< "key=value" (--set), applied in order
  bool check_closed_loop = true;       ///< build the plant and check each loop's stability
  /// A [[runs]] entry of the file: its `set` overrides are applied before `overrides`, the
  /// result's `run` is its name and `runs` is empty. "" = the file itself.
  std::string run;
  /// The file's text when it was already read: load_scenario() then does not open the file
  /// (a FIFO or a pipe is read once). Shared, not copied, between the loads of a file's runs.
  std::shared_ptr<const std::string> text;
};

/// Loads a TOML scenario, or a JSON one (a summary.json, whose "config" is used, or a bare
/// config object): parse, apply overrides, apply defaults, validate, build. Never throws for
/// bad input: every problem is in the result.
[[nodiscard]] LoadResult load_scenario(const std::filesystem::path& file,
                                       const LoadOptions& options = {});
/// The same from text; `file_label` names it in messages, `base_dir` resolves plant.file.
[[nodiscard]] LoadResult load_scenario_text(const std::string& text, const std::string& file_label,
                                            const std::filesystem::path& base_dir,
                                            const LoadOptions& options = {}, bool json = false);

/// Every run of a scenario file: its [[runs]] entries (each the file with the run's `set`
/// applied, then the command line's overrides), or the file itself when it has none.
struct RunsLoadResult {
  std::vector<Scenario> scenarios;  ///< one per run, in file order; empty on any error
  std::vector<RunSpec> runs;        ///< the file's [[runs]] (empty: the file is one run)
  /// Every problem: the file's own, then each run's that the file does not already have.
  std::vector<ScenarioProblem> problems;
  /// The file itself, its [[runs]] included (what `smlc validate` prints), when it is valid.
  std::optional<Scenario> file_scenario;
  [[nodiscard]] bool ok() const noexcept { return !scenarios.empty(); }
  [[nodiscard]] std::string problems_text() const;  ///< one per line
};

/// Loads the file and each of its runs (validating every one), reading the file once. Never
/// throws for bad input.
[[nodiscard]] RunsLoadResult load_scenario_runs(const std::filesystem::path& file,
                                                const LoadOptions& options = {});
/// The same from text (as load_scenario_text: `file_label` names it in messages, `base_dir`
/// resolves plant.file; JSON when `json`).
[[nodiscard]] RunsLoadResult load_scenario_runs_text(const std::string& text,
                                                     const std::string& file_label,
                                                     const std::filesystem::path& base_dir,
                                                     const LoadOptions& options = {},
                                                     bool json = false);

/// The resolved configuration as JSON text (the `config` of summary.json, keys in table order,
/// numbers in shortest round-trip form) and as TOML text (a scenario file). Both reload to the
/// same Scenario.
[[nodiscard]] std::string to_json(const Scenario& s, int indent = 2);
[[nodiscard]] std::string to_toml(const Scenario& s);

/// The discrete plant at the controller's sample time / substeps (ZOH; delay as configured).
/// Throws std::invalid_argument (from the LTI toolkit) on a bad plant.
[[nodiscard]] StateSpace discrete_plant(const Scenario& s);

/// A block discretised at its own rate (the kernel's LtiBlock runs it).
struct DiscreteBlock {
  std::string key;       ///< "controllers.pid" or "blocks.n1"
  StateSpace sys;        ///< discrete SISO, dt = 1/rate_hz
  int rate_divisor = 1;  ///< the block runs at Ts / rate_divisor
};
/// The discrete blocks of controller c in series order: an lti controller's own block then its
/// filters; a plug-in's those of its feedback controller; none for pd* / smlc* without
/// feedback. Throws std::invalid_argument (naming the key) for a block that cannot be built.
[[nodiscard]] std::vector<DiscreteBlock> controller_blocks(const Scenario& s,
                                                           const ControllerConfig& c);
/// One block discretised (the checks of the loader are not repeated). Throws.
[[nodiscard]] DiscreteBlock discrete_block(const BlockConfig& b, double sample_rate_hz);

/// The loop of an lti controller or a learning plug-in on the scenario's plant (at Ts /
/// plant.substeps, with the sensor delay), lifted exactly to the controller rate
/// (analysis::lifted_loop): inputs [w~; d], outputs [e; s]. For a plug-in, its injection point
/// and learning signal; for an lti controller, w~ at the plant input and s = C e. The map from
/// w~ to s (input 0 to output 1) is the learning's linear map. Throws std::invalid_argument.
[[nodiscard]] StateSpace lifted_feedback_loop(const Scenario& s, const ControllerConfig& c);
/// The same with the injection point and learning signal given.
[[nodiscard]] StateSpace lifted_feedback_loop(const Scenario& s, const ControllerConfig& c,
                                              InjectionPoint inject, LearningSignal learn);

/// The loop of an lti controller (or a plug-in's feedback) broken at the sensor sample and lifted
/// exactly to the controller rate (analysis::LiftedLoopSpec::open_at_sensor): the open loop
/// L(z) at Ts from the chain's input to the sensor's reading, every block at its rate, the plant
/// at Ts / plant.substeps with its delays, the sensor delay; SISO. What smlc bode and margins
/// show of a multirate loop (docs/lti.md "Multirate loops"). Throws std::invalid_argument.
[[nodiscard]] StateSpace lifted_open_loop(const Scenario& s, const ControllerConfig& c);
/// The loop map from a peer's w (rc*, afc*: entering with the feedback's sign) to the error it
/// measures (the lifted loop, lifted_feedback_loop, with the sensor delay), discrete SISO at
/// Ts. Throws std::invalid_argument.
[[nodiscard]] StateSpace peer_map(const Scenario& s, const ControllerConfig& c);
/// The harmonics a peer learns by default: the disturbance's and the runout's orders with a
/// nonzero amplitude, and 0 with a bias, sorted.
[[nodiscard]] std::vector<int> peer_default_harmonics(const Scenario& s);
/// The frequencies an rc* peer is tuned and rated at: the default harmonics' orders h at
/// h / (N dt) below Nyquist (N = round(T fs), the RC's memory), or 1 / (N dt) when there is none.
[[nodiscard]] std::vector<double> peer_learned_hz(const Scenario& s, const ControllerConfig& c);

/// A peer's predicted convergence, from its own analysis on peer_map: rc*:
/// analysis::check_repetitive, |lambda| at peer_learned_hz; afc*: analysis::predict_afc,
/// |p_h|^(fs T) at its harmonics. `factor_per_period` is the slowest (largest) of them.
struct PeerPrediction {
  double factor_per_period = 0;
  std::vector<double> harmonic_hz;      ///< where each rate applies
  std::vector<double> harmonic_factor;  ///< the predicted rate per period there
  bool stable = false;                  ///< RC: check_repetitive; AFC: every pole inside
  std::string basis;                    ///< what the factor is (summary.json's wording)
};
/// Throws std::invalid_argument (the loop cannot be built, or the analysis refuses it).
[[nodiscard]] PeerPrediction predict_peer(const Scenario& s, const ControllerConfig& c);

/// Keys with a numeric value for sweeps: reads a key's value (nullopt when not numeric or not
/// set) so that a sweep can name it in its table.
[[nodiscard]] std::optional<double> numeric_value(const Scenario& s, const std::string& key);

}  // namespace smlc::scenario
