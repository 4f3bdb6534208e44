#include "smlc/scenario/keys.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <sstream>

#include "smlc/control/problem.hpp"
#include "smlc/kernel/repetitive.hpp"

namespace smlc::scenario {

void add_controller_block_keys(std::vector<KeySpec>& k);
void add_peer_keys(std::vector<KeySpec>& k);

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<KeySpec> build_table() {
  using T = KeyType;
  std::vector<KeySpec> k;
  // --- top level
  k.push_back({"name", T::kString, "-", "the file's name without extension",
               "scenario name: summary.json's `scenario` and the .mat file's name (the naming "
               "rule: 1 to 48 ASCII letters, digits, _ and -, first a letter or digit)"});
  k.push_back({"description", T::kString, "-", "\"\"", "free text"});
  k.push_back({"seed", T::kInt, "-", "1",
               "seed of every random source (stream i draws from derive_seed(seed, i))", 0});
  k.push_back(
      {"sample_rate_hz", T::kFloat, "Hz", "100000", "controller sample rate fs", 0, kInf, true});
  k.push_back({"duration_s", T::kFloat, "s", "none", "run length (give this or duration_periods)",
               0, kInf, true});
  k.push_back({"duration_periods", T::kFloat, "periods", "20",
               "run length in disturbance periods 1/f0 (used when duration_s is not given)", 0,
               kInf, true});
  k.push_back({"allow_undersampled_basis", T::kBool, "-", "false",
               "run a basis whose support d = 2T/N spans fewer than two samples (Eq. 14; the "
               "paper's Section 4 case) with a warning instead of an error"});
  k.push_back({"divergence_bound_factor", T::kFloat, "-", "1000",
               "a controller diverged when |e| exceeds this multiple of the pd baseline's steady "
               "peak error (DESIGN.md section 4)",
               0, kInf, true});
  k.push_back({"divergence_bound_um", T::kFloat, "um", "0",
               "explicit divergence bound on |e| (0: use divergence_bound_factor)", 0});
  // --- plant
  k.push_back({"plant.type",
               T::kString,
               "-",
               "\"vcm\"",
               "vcm: the paper's VCM, Eq. (22) and Table 1; ss: inline state space (A, B, C, D); "
               "tf: inline transfer function (num, den); file: A, B, C, D or num, den read from "
               "plant.file; ieej_v1: the IEEJ HDD benchmark's plant, case plant.case "
               "(docs/benchmark.md; output in um, 0.254 um per track)",
               -kInf,
               kInf,
               false,
               {"vcm", "ss", "tf", "file", "ieej_v1"}});
  k.push_back({"plant.case",
               T::kInt,
               "-",
               "1",
               "the IEEJ benchmark's case: 10 mechanical models x 3 loop gains (1 = nominal)",
               1,
               30,
               false,
               {},
               "ieej_v1"});
  k.push_back({"plant.k",
               T::kFloat,
               "um/(A s^2)",
               "1.3e8",
               "gain k of Eq. (22) (Table 1's K)",
               0,
               kInf,
               true,
               {},
               "vcm"});
  k.push_back({"plant.f1_hz",
               T::kFloat,
               "Hz",
               "5200",
               "first resonance (Table 1)",
               0,
               kInf,
               true,
               {},
               "vcm"});
  k.push_back({"plant.f2_hz",
               T::kFloat,
               "Hz",
               "6100",
               "second resonance (Table 1)",
               0,
               kInf,
               true,
               {},
               "vcm"});
  k.push_back({"plant.zeta1",
               T::kFloat,
               "-",
               "0.02",
               "first damping factor (Table 1)",
               0,
               kInf,
               false,
               {},
               "vcm"});
  k.push_back({"plant.zeta2",
               T::kFloat,
               "-",
               "0.01",
               "second damping factor (Table 1)",
               0,
               kInf,
               false,
               {},
               "vcm"});
  k.push_back({"plant.gamma1",
               T::kFloat,
               "-",
               "-1.2",
               "residue of the first mode (Table 1)",
               -kInf,
               kInf,
               false,
               {},
               "vcm"});
  k.push_back({"plant.gamma2",
               T::kFloat,
               "-",
               "-0.2",
               "residue of the second mode (Table 1)",
               -kInf,
               kInf,
               false,
               {},
               "vcm"});
  k.push_back({"plant.delay_s", T::kFloat, "s", "88e-6 (vcm), 0 (ss, tf, file)",
               "input delay T_d of Eq. (22) as given (before delay_convention)", 0});
  k.push_back({"plant.delay_convention",
               T::kString,
               "-",
               "\"table1\"",
               "table1: T_d as Table 1 gives it (includes the 11 kHz ZOH half sample, the "
               "paper's model literally); transport: T_d minus 0.5/11000 s (the transport part "
               "alone; the ZOH at fs adds its own half sample)",
               -kInf,
               kInf,
               false,
               {"table1", "transport"},
               "vcm"});
  k.push_back({"plant.delay_model",
               T::kString,
               "-",
               "\"pade\"",
               "pade: Pade approximant of order pade_order (the paper's choice); exact: whole "
               "samples plus a fractional ZOH split; none: no delay",
               -kInf,
               kInf,
               false,
               {"pade", "exact", "none"}});
  k.push_back({"plant.pade_order", T::kInt, "-", "3", "order of the Pade approximant", 1, 10});
  k.push_back({"plant.substeps", T::kInt, "-", "1",
               "plant steps per controller sample (plant rate = fs x substeps)", 1, 1000});
  k.push_back({"plant.A", T::kMatrix, "-", "", "state matrix (ss)", -kInf, kInf, false, {}, "ss"});
  k.push_back({"plant.B",
               T::kMatrix,
               "-",
               "",
               "input matrix, one column: input current in A (ss)",
               -kInf,
               kInf,
               false,
               {},
               "ss"});
  k.push_back({"plant.C",
               T::kMatrix,
               "-",
               "",
               "output matrix, one row: position in um (ss)",
               -kInf,
               kInf,
               false,
               {},
               "ss"});
  k.push_back({"plant.D",
               T::kMatrix,
               "-",
               "[[0.0]]",
               "feedthrough; must be 0 (ss)",
               -kInf,
               kInf,
               false,
               {},
               "ss"});
  k.push_back({"plant.num",
               T::kFloatArray,
               "-",
               "",
               "numerator, highest power first: um per A (tf)",
               -kInf,
               kInf,
               false,
               {},
               "tf"});
  k.push_back({"plant.den",
               T::kFloatArray,
               "-",
               "",
               "denominator, highest power first (tf)",
               -kInf,
               kInf,
               false,
               {},
               "tf"});
  k.push_back({"plant.dt_s", T::kFloat, "s", "0",
               "sample time of an inline plant: 0 = continuous (discretised by ZOH at "
               "fs x substeps), else it must equal 1/(fs x substeps) (ss, tf, file)",
               0});
  k.push_back({"plant.file",
               T::kString,
               "-",
               "",
               "TOML file with A, B, C, D (and dt_s) or num, den (and dt_s), relative to the "
               "scenario's folder (file)",
               -kInf,
               kInf,
               false,
               {},
               "file"});
  // --- disturbance
  k.push_back({"disturbance.f0_hz", T::kFloat, "Hz", "60",
               "fundamental of the input disturbance (Eq. 23's omega); also the period of the "
               "metrics",
               0, kInf, true});
  k.push_back(
      {"disturbance.bias_a", T::kFloat, "A", "0.001", "constant part (Eq. 23: 0.01 x 0.1)"});
  k.push_back({"disturbance.harmonic_orders", T::kIntArray, "-", "[1, 2, 4]",
               "harmonic orders h of the composite sinusoid sum a_h sin(2 pi h f0 t + phi_h)", 1});
  k.push_back({"disturbance.harmonic_amplitudes_a", T::kFloatArray, "A", "[0.01, 0.005, 0.0025]",
               "peak amplitude a_h of each harmonic (Eq. 23)"});
  k.push_back({"disturbance.harmonic_phases_rad", T::kFloatArray, "rad", "zeros",
               "phase phi_h of each harmonic at t = 0"});
  k.push_back({"disturbance.input_noise_std_a", T::kFloat, "A", "0",
               "white noise added to the input (standard deviation)", 0});
  k.push_back({"disturbance.input_noise_at_plant_rate", T::kBool, "-", "false",
               "draw the white input noise at the plant rate sample_rate_hz x plant.substeps "
               "(input_noise_std_a per plant sample: force noise at the fast rate)"});
  k.push_back({"disturbance.rro_um", T::kFloatArray, "um", "[]",
               "repeatable runout: the track position over one period 1/f0 (equally spaced, "
               "linearly interpolated), the reference the head must follow"});
  // --- sensor-side runout, shaped noise, the repeatable metrics (load_sensor_side.cpp)
  k.push_back({"runout.harmonic_orders", T::kIntArray, "-", "[]",
               "runout at the sensor: harmonic orders h of the rotation disturbance.f0_hz, "
               "added to the measurement as sum a_h sin(2 pi h f0 t + phi_h)",
               1});
  k.push_back({"runout.harmonic_amplitudes_um", T::kFloatArray, "um", "[]",
               "peak amplitude a_h of each runout harmonic"});
  k.push_back({"runout.harmonic_phases_rad", T::kFloatArray, "rad", "zeros",
               "phase phi_h of each runout harmonic at t = 0 (not with random_phases)"});
  k.push_back({"runout.random_phases", T::kBool, "-", "false",
               "draw each runout harmonic's phase uniformly in [0, 2 pi) from random stream 3 "
               "of the seed"});
  k.push_back({"runout.table_um", T::kFloatArray, "um", "[]",
               "runout at the sensor: one value per sector (per sample), sample_rate_hz / "
               "disturbance.f0_hz values repeated every revolution (not with table_file)"});
  k.push_back({"runout.table_file", T::kString, "-", "\"\"",
               "the runout table from a file, relative to the scenario's folder: .csv (numbers "
               "separated by commas or line breaks, # comments), .toml (the array under "
               "table_variable) or .mat (the double vector table_variable, via libmatio)"});
  k.push_back({"runout.table_variable", T::kString, "-", "\"RROSequence\"",
               "the .mat variable or TOML key holding the runout table"});
  k.push_back({"runout.table_scale", T::kFloat, "um/unit", "1",
               "factor applied to the file's table values (e.g. 0.254 um per track)"});
  k.push_back({"flutter.location",
               T::kString,
               "-",
               "\"sensor\"",
               "where the shaped noise is added: sensor (to the measurement, um, at "
               "sample_rate_hz) or input (to the plant input, A, at the plant rate)",
               -kInf,
               kInf,
               false,
               {"sensor", "input"}});
  k.push_back({"flutter.frequencies_hz", T::kFloatArray, "Hz", "[]",
               "centre frequency of each resonant filter 2 zeta w^2 / (s^2 + 2 zeta w s + w^2) "
               "(ZOH-discretised, driven by its own white noise: stream 16 + i)",
               0, kInf, true});
  k.push_back({"flutter.damping", T::kFloatArray, "-", "[]", "damping ratio zeta of each filter", 0,
               1, true});
  k.push_back({"flutter.gains", T::kFloatArray, "um or A", "[]",
               "standard deviation per sample of each filter's white drive (um at the sensor, "
               "A at the input)",
               0});
  k.push_back({"metrics.discard_s", T::kFloat, "s", "half the run",
               "PES samples before this time are not used by the repeatable / non-repeatable "
               "split (default: the last half of the run in whole revolutions)",
               0});
  k.push_back({"metrics.position_unit",
               T::kString,
               "-",
               "\"um\"",
               "unit of the repeatable / non-repeatable split in summary.json: um, or track "
               "(um / metrics.track_pitch_um)",
               -kInf,
               kInf,
               false,
               {"um", "track"}});
  k.push_back({"metrics.track_pitch_um", T::kFloat, "um", "0",
               "track pitch: > 0 also reports the split in % of it (required with "
               "position_unit = track)",
               0});
  // --- sensor, actuator
  k.push_back({"sensor.noise_std_um", T::kFloat, "um", "0",
               "white measurement noise (standard deviation)", 0});
  k.push_back({"sensor.quantization_um", T::kFloat, "um", "0",
               "measurement resolution (0 = none; mid-tread rounding)", 0});
  k.push_back(
      {"sensor.delay_samples", T::kInt, "samples", "0", "whole-sample measurement delay", 0, 63});
  k.push_back({"actuator.saturation_a", T::kFloat, "A", "0",
               "current limit |u| <= saturation_a (0 = none)", 0});
  // --- record
  k.push_back({"record.signals",
               T::kStringArray,
               "-",
               "[\"e\", \"u\", \"w\"]",
               "signals in timeseries.csv and the .mat: e (true error, um), u (command, A), w "
               "(learned feedforward, A), s (sliding variable, um/s), y (measurement, um)",
               -kInf,
               kInf,
               false,
               {"e", "u", "w", "s", "y"}});
  k.push_back({"record.decimation", T::kInt, "-", "1",
               "record every n-th sample (metrics always use every sample)", 1});
  // --- controllers
  const auto common = [&](std::string_view prefix) {
    const bool smlc = prefix == "controllers.<smlc*>.";
    auto key = [&](std::string_view leaf) {
      static std::deque<std::string> storage;  // deque: elements never move (views stay valid)
      storage.push_back(std::string(prefix) + std::string(leaf));
      return std::string_view(storage.back());
    };
    k.push_back({key("K"), T::kFloat, "A/(um/s)", "", "K of Eq. (10) (= K_D), required", 0});
    k.push_back(
        {key("Lambda"), T::kFloat, "1/s", "", "Lambda of Eq. (8) (= K_P/K_D), required", 0});
    k.push_back({key("Gamma"), T::kFloat, "1/s^2", "0", "Gamma of Eq. (8) (= K_I/K_D)", 0});
    k.push_back({key("u_limit_a"), T::kFloat, "A", "actuator.saturation_a",
                 "the controller's own limit: integral (and learning) frozen while saturated", 0});
    if (!smlc) return;
    k.push_back({key("Q"), T::kFloat, "A", "0", "switching gain Q of Eq. (10)", 0});
    k.push_back({key("KL"), T::kFloat, "A/um", "", "learning gain K_L of Eq. (13), required", 0});
    k.push_back({key("N"), T::kInt, "-", "",
                 "independent shape functions on the period (Eq. 14: h = T/N, d = 2h), required "
                 "with basis = \"hat\"",
                 2});
    k.push_back({key("basis"),
                 T::kString,
                 "-",
                 "\"hat\"",
                 "shape functions: hat (N hats of support 2T/N, Eq. 14) or fourier (1, cos and sin "
                 "of harmonics 1..H: N = 2H + 1 coefficients, all learned every sample; Sec. 4)",
                 -kInf,
                 kInf,
                 false,
                 {"hat", "fourier"}});
    k.push_back({key("H"), T::kInt, "-", "",
                 "harmonics of the Fourier basis (H/T below Nyquist), required with basis = "
                 "\"fourier\" (then N is not given)",
                 1});
    k.push_back({key("period_s"), T::kFloat, "s", "1/disturbance.f0_hz",
                 "the learning period T the controller assumes", 0, kInf, true});
    k.push_back({key("sp_s"), T::kFloat, "s", "0 (or from sp_over_h)",
                 "kernel span sp of Fig. 4 (0 = Dirac kernel)", 0});
    k.push_back({key("sp_over_h"), T::kFloat, "-", "none",
                 "kernel span in knot spacings h = T/N (instead of sp_s)", 0});
    k.push_back({key("kernel_normalization"),
                 T::kString,
                 "-",
                 "\"unit_area\"",
                 "unit_area (integral of the kernel = 1) or peak_one (scales K_L by (sp/2)^2)",
                 -kInf,
                 kInf,
                 false,
                 {"unit_area", "peak_one"}});
    k.push_back({key("lead_samples"), T::kInt, "samples", "0",
                 "phase lead of the update (0 = the paper's law; DESIGN.md section 2)", 0});
    k.push_back({key("boundary_layer"), T::kFloat, "um/s", "0",
                 "phi of sat(s/phi) instead of sgn(s) (0 = sgn, the paper's law)", 0});
    k.push_back({key("leakage_per_s"), T::kFloat, "1/s", "0",
                 "coefficient leakage sigma (0 = none, the paper's law)", 0});
    k.push_back({key("target_factor"), T::kFloat, "-", "none (K_L as given)",
                 "given: K_L is tuned by the SMLC's own convergence analysis on the grid "
                 "KL 2^(k/2) from the KL given: the first K_L whose predicted factor per period "
                 "is at most this, else the fastest found (docs/controllers.md section 4)",
                 0, 1, true});
  };
  common("controllers.<pd*>.");
  common("controllers.<smlc*>.");
  add_controller_block_keys(k);
  add_peer_keys(k);
  // --- [[events]]: applied before the tick they fall on (messages number them from 1)
  k.push_back({"events[].kind",
               T::kString,
               "-",
               "",
               "what happens (required): sensor_dropout (samples), measurement_glitch (size_um), "
               "actuator_limit (limit_a), disturbance_scale (factor), disturbance_phase_jump "
               "(phase_rad), disturbance_frequency (f0_hz), controller_period (period_s, "
               "controller)",
               -kInf,
               kInf,
               false,
               {"sensor_dropout", "measurement_glitch", "actuator_limit", "disturbance_scale",
                "disturbance_phase_jump", "disturbance_frequency", "controller_period"}});
  k.push_back({"events[].time_s", T::kFloat, "s", "",
               "when: the first tick at or after it (give this or time_periods)", 0});
  k.push_back({"events[].time_periods", T::kFloat, "periods", "",
               "when, in disturbance periods 1/f0: a whole number is the first tick of that "
               "period, ceil(j fs T), as the metrics count periods",
               0});
  k.push_back({"events[].samples", T::kInt, "samples", "",
               "sensor_dropout: the measurement is NaN for this many samples (the controller "
               "holds; DESIGN.md section 4)",
               1});
  k.push_back({"events[].size_um", T::kFloat, "um", "",
               "measurement_glitch: added to the measurement of that one sample"});
  k.push_back({"events[].limit_a", T::kFloat, "A", "",
               "actuator_limit: the actuator's new limit |u| <= limit_a for every controller "
               "(0 = none); the controllers' own u_limit_a are unchanged",
               0});
  k.push_back({"events[].factor", T::kFloat, "-", "",
               "disturbance_scale: the periodic disturbance (bias and harmonics) is multiplied "
               "by it from then on (an amplitude step; factors of several events multiply)"});
  k.push_back({"events[].phase_rad", T::kFloat, "rad", "",
               "disturbance_phase_jump: the periodic disturbance's phase theta jumps by it"});
  k.push_back({"events[].f0_hz", T::kFloat, "Hz", "",
               "disturbance_frequency: the disturbance's new fundamental (the controllers keep "
               "their period_s; the metrics keep 1/f0 of the start)",
               0, kInf, true});
  k.push_back({"events[].period_s", T::kFloat, "s", "",
               "controller_period: the learning period T told to the learning controller(s) "
               "(an index pulse); the learned coefficients are kept",
               0, kInf, true});
  k.push_back({"events[].controller", T::kString, "-", "\"\" (every learning controller)",
               "controller_period: the learning controller told"});
  // --- [[runs]]: the cases of one scenario (smlc run writes one folder per run)
  k.push_back({"runs[].name", T::kString, "-", "",
               "the run's folder name (required, unique regardless of letter case; the "
               "naming rule of `name`)"});
  k.push_back({"runs[].set", T::kStringArray, "-", "[]",
               "overrides \"key=value\" applied to this scenario for the run (as --set; the "
               "command line's --set comes after them)"});
  return k;
}

}  // namespace

// The keys of the feedback blocks (docs/controller.md): an lti controller's own block
// (controllers.<lti>.*), the [blocks.<name>] tables its filters name, and the learning
// plug-in's keys of an smlc* controller.
void add_controller_block_keys(std::vector<KeySpec>& k) {
  using T = KeyType;
  auto key = [](std::string_view prefix, std::string_view leaf) {
    static std::deque<std::string> storage;  // deque: elements never move (views stay valid)
    storage.push_back(std::string(prefix) + std::string(leaf));
    return std::string_view(storage.back());
  };
  const std::string_view smlc = "controllers.<smlc*>.";
  k.push_back({key(smlc, "feedback"), T::kString, "-", "\"\" (u = w~ - K s - Q sgn s)",
               "the learning plug-in: the name of an lti controller of this file whose C(z) is "
               "the feedback, u = w~ - C(z) e - Q sgn(s) (K is then not given)"});
  k.push_back({key(smlc, "learn_from"),
               T::kString,
               "-",
               "\"surface\"",
               "with feedback: what drives the learning: surface (s of Eq. 8 from Lambda, Gamma) "
               "or feedback (s = the output of the blocks before the injection point, C e)",
               -kInf,
               kInf,
               false,
               {"surface", "feedback"}});
  k.push_back({key(smlc, "inject"),
               T::kString,
               "-",
               "\"plant_input\"",
               "with feedback: where w~ - Q sgn(s) enters: plant_input (after the whole chain) or "
               "before_filters (after the controller's own block, through its filters)",
               -kInf,
               kInf,
               false,
               {"plant_input", "before_filters"}});
  const std::string_view lti = "controllers.<lti>.";
  k.push_back({key(lti, "type"),
               T::kString,
               "-",
               "",
               "required for a controller whose name starts with neither pd nor smlc: lti, the "
               "feedback u = -C(z) e of the block below followed by its filters",
               -kInf,
               kInf,
               false,
               {"lti"}});
  k.push_back({key(lti, "filters"), T::kStringArray, "-", "[]",
               "names of [blocks.<name>] tables applied in series after the controller's own "
               "block, in this order"});
  for (const std::string_view pre : {lti, std::string_view("blocks.<name>.")}) {
    k.push_back({key(pre, "design"),
                 T::kString,
                 "-",
                 "",
                 "the block (required): ss (A, B, C, D), tf (num, den), file (A, B, C, D or num, "
                 "den from a .toml, .json or .mat), gain (k), pid, notch, peak, lead_lag, "
                 "lowpass",
                 -kInf,
                 kInf,
                 false,
                 {"ss", "tf", "file", "gain", "pid", "notch", "peak", "lead_lag", "lowpass"}});
    k.push_back({key(pre, "A"), T::kMatrix, "-", "", "ss: state matrix"});
    k.push_back({key(pre, "B"), T::kMatrix, "-", "", "ss: input matrix (one column)"});
    k.push_back({key(pre, "C"), T::kMatrix, "-", "", "ss: output matrix (one row)"});
    k.push_back({key(pre, "D"), T::kMatrix, "-", "[[0]]", "ss: feedthrough"});
    k.push_back({key(pre, "num"), T::kFloatArray, "-", "", "tf: numerator, highest power first"});
    k.push_back({key(pre, "den"), T::kFloatArray, "-", "", "tf: denominator, highest power first"});
    k.push_back({key(pre, "dt_s"), T::kFloat, "s", "0",
                 "ss, tf, file: 0 = continuous (discretised by method), else the block's own "
                 "sample time 1/rate_hz",
                 0});
    k.push_back({key(pre, "file"), T::kString, "-", "",
                 "file: path (relative to the scenario) of a .toml/.json with A, B, C, D or "
                 "num, den (and dt_s), or a .mat holding those variables"});
    k.push_back({key(pre, "k"), T::kFloat, "-", "1", "gain: the static gain"});
    k.push_back({key(pre, "kp"), T::kFloat, "A/um", "0",
                 "pid: proportional gain of kp + ki/s + kd s/(tf_s s + 1)"});
    k.push_back({key(pre, "ki"), T::kFloat, "A/(um s)", "0", "pid: integral gain"});
    k.push_back({key(pre, "kd"), T::kFloat, "A s/um", "0", "pid: derivative gain"});
    k.push_back({key(pre, "tf_s"), T::kFloat, "s", "0",
                 "pid: derivative filter time constant (> 0 when kd != 0)", 0});
    k.push_back({key(pre, "frequency_hz"), T::kFloat, "Hz", "",
                 "notch, peak: centre frequency (below the block's Nyquist rate_hz/2)", 0, kInf,
                 true});
    k.push_back({key(pre, "zeta_num"), T::kFloat, "-", "",
                 "notch: numerator damping (depth zeta_num/zeta_den at the centre)", 0});
    k.push_back({key(pre, "zeta_den"), T::kFloat, "-", "", "notch: denominator damping (width)", 0,
                 kInf, true});
    k.push_back({key(pre, "zeta"), T::kFloat, "-", "0.7071067811865476 (lowpass)",
                 "peak: damping; lowpass (order 2): damping", 0, kInf, true});
    k.push_back(
        {key(pre, "gain"), T::kFloat, "-", "1",
         "peak: gain at the centre (> 0); lead_lag: the gain of gain (s/wz + 1)/(s/wp + 1)"});
    k.push_back({key(pre, "zero_hz"), T::kFloat, "Hz", "", "lead_lag: the zero", 0, kInf, true});
    k.push_back({key(pre, "pole_hz"), T::kFloat, "Hz", "", "lead_lag: the pole", 0, kInf, true});
    k.push_back(
        {key(pre, "cutoff_hz"), T::kFloat, "Hz", "", "lowpass: the cut-off", 0, kInf, true});
    k.push_back({key(pre, "order"), T::kInt, "-", "1", "lowpass: 1 or 2", 1, 2});
    k.push_back({key(pre, "method"),
                 T::kString,
                 "-",
                 "\"tustin\"",
                 "discretisation of a continuous block (c2d): zoh, tustin, matched",
                 -kInf,
                 kInf,
                 false,
                 {"zoh", "tustin", "matched"}});
    k.push_back({key(pre, "prewarp_hz"), T::kFloat, "Hz", "frequency_hz (notch, peak), else 0",
                 "tustin: the frequency where the discretisation is exact (0 = none)", 0});
    k.push_back({key(pre, "rate_hz"), T::kFloat, "Hz", "sample_rate_hz",
                 "the block's own rate: sample_rate_hz times an integer m that divides "
                 "plant.substeps (the block runs at Ts/m)",
                 0, kInf, true});
  }
}

// The peers' keys (docs/controllers.md): the repetitive controller (controllers.<rc*>.*) and
// adaptive feedforward cancellation (controllers.<afc*>.*), both plug-ins on an lti
// controller's C(z) (load_peers.cpp).
void add_peer_keys(std::vector<KeySpec>& k) {
  using T = KeyType;
  auto key = [](std::string_view prefix, std::string_view leaf) {
    static std::deque<std::string> storage;  // deque: elements never move (views stay valid)
    storage.push_back(std::string(prefix) + std::string(leaf));
    return std::string_view(storage.back());
  };
  for (const std::string_view pre :
       {std::string_view("controllers.<rc*>."), std::string_view("controllers.<afc*>.")}) {
    const bool rc = pre == "controllers.<rc*>.";
    k.push_back({key(pre, "feedback"), T::kString, "-", "",
                 "required: the name of an lti controller of this file whose C(z) is the "
                 "baseline; w enters with the sign of C e (u = -F C e - w at plant_input)"});
    k.push_back({key(pre, "inject"),
                 T::kString,
                 "-",
                 "\"plant_input\"",
                 "where w enters: plant_input (after the whole chain) or before_filters (after "
                 "the controller's own block, through its filters)",
                 -kInf,
                 kInf,
                 false,
                 {"plant_input", "before_filters"}});
    k.push_back({key(pre, "period_s"), T::kFloat, "s", "1/disturbance.f0_hz",
                 rc ? "the period T the controller assumes: N = round(T fs) samples of memory"
                    : "the period T the controller assumes (harmonic n is n/T)",
                 0, kInf, true});
    k.push_back({key(pre, "target_factor"), T::kFloat, "-", "0.5",
                 rc ? "the tuning's target per period for the slowest learned harmonic (used "
                      "when kr is not given)"
                    : "the tuning's target per period for each harmonic (used when mu is not "
                      "given)",
                 0, 1, true});
    if (rc) {
      k.push_back({key(pre, "kr"), T::kFloat, "A/um", "from check_repetitive (target_factor)",
                   "learning gain k_r of v = w + k_r e[k + lead]", 0, kInf, true});
      k.push_back({key(pre, "lead_samples"), T::kInt, "samples", "from check_repetitive",
                   "the phase lead k (z^k) of the update", 0, 1024});
      k.push_back({key(pre, "q_half_order"), T::kInt, "-", "from check_repetitive",
                   "Q-filter of 2m + 1 taps (Hamming-windowed sinc, zero phase); 0 = Q = 1", 0,
                   kMaxQFilterHalfOrder});
      k.push_back({key(pre, "q_cutoff_hz"), T::kFloat, "Hz", "from check_repetitive",
                   "the Q-filter's cut-off f_c (below sample_rate_hz / 2; with q_half_order > 0)",
                   0, kInf, true});
    } else {
      k.push_back({key(pre, "harmonics"), T::kIntArray, "-",
                   "the disturbance's and the runout's orders (0 with a bias)",
                   "the harmonics n/T cancelled (order 0 = the bias), distinct, below Nyquist", 0,
                   1e9});
      k.push_back({key(pre, "mu"), T::kFloatArray, "A/um", "from tune_afc (target_factor)",
                   "adaptation gain mu_h of each harmonic", 0});
      k.push_back({key(pre, "phase_rad"), T::kFloatArray, "rad", "arg G at each harmonic",
                   "phase compensation phi_h of each harmonic (G: the loop's map w -> e)"});
    }
  }
}

namespace {

std::string_view last_component(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot == std::string_view::npos ? key : key.substr(dot + 1);
}
std::string_view parent(std::string_view key) {
  const auto dot = key.rfind('.');
  return dot == std::string_view::npos ? std::string_view() : key.substr(0, dot);
}

// The table form of a concrete key: controllers.NAME.leaf -> controllers.<pd*>.leaf etc.
std::string generic_key(std::string_view key) {
  // events[3].kind -> events[].kind, runs[1].set -> runs[].set
  for (std::string_view arr : {std::string_view("events["), std::string_view("runs[")}) {
    if (key.substr(0, arr.size()) != arr) continue;
    const auto close = key.find(']');
    if (close == std::string_view::npos) return std::string(key);
    return std::string(arr) + std::string(key.substr(close));
  }
  constexpr std::string_view kBlocks = "blocks.";
  if (key.substr(0, kBlocks.size()) == kBlocks) {
    const auto dot = key.find('.', kBlocks.size());
    if (dot == std::string_view::npos) return std::string(key);
    return std::string(kBlocks) + "<name>" + std::string(key.substr(dot));
  }
  constexpr std::string_view kCtl = "controllers.";
  if (key.substr(0, kCtl.size()) != kCtl) return std::string(key);
  const std::string_view rest = key.substr(kCtl.size());
  const auto dot = rest.find('.');
  if (dot == std::string_view::npos) return std::string(key);
  const std::string_view name = rest.substr(0, dot);
  const std::string_view leaf = rest.substr(dot + 1);
  // Names that start with none of smlc, pd, rc, afc are lti controllers (type = "lti").
  const char* kind = name.substr(0, 4) == "smlc"  ? "<smlc*>"
                     : name.substr(0, 2) == "pd"  ? "<pd*>"
                     : name.substr(0, 2) == "rc"  ? "<rc*>"
                     : name.substr(0, 3) == "afc" ? "<afc*>"
                                                  : "<lti>";
  return std::string(kCtl) + kind + "." + std::string(leaf);
}

}  // namespace

std::string_view to_string(KeyType t) noexcept {
  switch (t) {
    case KeyType::kBool:
      return "boolean";
    case KeyType::kInt:
      return "integer";
    case KeyType::kFloat:
      return "number";
    case KeyType::kString:
      return "string";
    case KeyType::kIntArray:
      return "array of integers";
    case KeyType::kFloatArray:
      return "array of numbers";
    case KeyType::kStringArray:
      return "array of strings";
    case KeyType::kMatrix:
      return "array of rows of numbers";
  }
  return "unknown";
}

const std::vector<KeySpec>& key_table() {
  static const std::vector<KeySpec> table = build_table();
  return table;
}

const KeySpec* find_key(std::string_view key) {
  const std::string g = generic_key(key);
  for (const KeySpec& s : key_table()) {
    if (s.key == g) return &s;
  }
  return nullptr;
}

int edit_distance(std::string_view a, std::string_view b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string suggest_key(std::string_view unknown) {
  const std::string g = generic_key(unknown);
  const std::string_view leaf = last_component(g);
  const std::string_view par = parent(g);
  std::string best;
  int best_d = 1 << 30;
  // A typed prefix of a key ("f1" for "f1_hz") counts as close as one edit.
  const auto score = [](std::string_view typed, std::string_view cand) {
    if (typed.size() >= 2 && cand.substr(0, typed.size()) == typed) return 1;
    return edit_distance(typed, cand);
  };
  for (const KeySpec& s : key_table()) {
    if (parent(s.key) != par) continue;
    const int d = score(leaf, last_component(s.key));
    if (d < best_d) {
      best_d = d;
      best = std::string(last_component(s.key));
    }
  }
  const int limit = std::max(2, static_cast<int>(leaf.size()) / 2);
  if (!best.empty() && best_d <= limit) {
    return std::string(parent(unknown)).empty() ? best : std::string(parent(unknown)) + "." + best;
  }
  // A key in the wrong table ("f1_hz" at the top level): the whole key, case-insensitively.
  best.clear();
  best_d = 1 << 30;
  for (const KeySpec& s : key_table()) {
    if (s.key.find('<') != std::string_view::npos) continue;
    const int d = std::min(edit_distance(g, s.key), edit_distance(leaf, last_component(s.key)));
    if (d < best_d) {
      best_d = d;
      best = std::string(s.key);
    }
  }
  return best_d <= limit ? best : std::string();
}

std::string suggest_table(std::string_view unknown) {
  static const std::vector<std::string_view> tables = {
      "plant",  "disturbance", "sensor",  "actuator",    "record",
      "runout", "flutter",     "metrics", "controllers", "blocks"};
  std::string best;
  int best_d = 1 << 30;
  for (std::string_view t : tables) {
    const int d = edit_distance(unknown, t);
    if (d < best_d) {
      best_d = d;
      best = std::string(t);
    }
  }
  return best_d <= std::max(2, static_cast<int>(unknown.size()) / 3) ? best : std::string();
}

std::string range_rule(const KeySpec& s) {
  std::string unit;
  if (s.unit != "-") {
    unit = " ";
    unit += s.unit;
  }
  const bool has_lo = std::isfinite(s.lo);
  const bool has_hi = std::isfinite(s.hi);
  if (has_lo && has_hi) {
    return "must be in [" + format_value(s.lo) + ", " + format_value(s.hi) + "]" + unit;
  }
  if (has_lo)
    return std::string("must be ") + (s.lo_open ? "> " : ">= ") + format_value(s.lo) + unit;
  if (has_hi) return "must be <= " + format_value(s.hi) + unit;
  return "must be finite" + unit;
}

std::string key_table_markdown() {
  std::ostringstream o;
  o << "| key | type | unit | default | allowed | meaning |\n";
  o << "|---|---|---|---|---|---|\n";
  for (const KeySpec& s : key_table()) {
    std::string allowed;
    if (!s.choices.empty()) {
      for (std::size_t i = 0; i < s.choices.size(); ++i) {
        allowed += (i ? ", " : "") + std::string("`") + std::string(s.choices[i]) + "`";
      }
    } else if (s.type != KeyType::kString && s.type != KeyType::kBool &&
               s.type != KeyType::kMatrix) {
      allowed = range_rule(s).substr(std::string("must be ").size());
    }
    std::string doc(s.doc);
    if (!s.applies_to.empty()) doc += " [plant.type = " + std::string(s.applies_to) + "]";
    o << "| `" << s.key << "` | " << to_string(s.type) << " | " << s.unit << " | "
      << (s.default_text.empty() ? "(required)" : std::string(s.default_text)) << " | " << allowed
      << " | " << doc << " |\n";
  }
  return o.str();
}

}  // namespace smlc::scenario
