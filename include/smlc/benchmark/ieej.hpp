#pragma once
/// The IEEJ HDD track-following benchmark, version 1 (shared/docs/IEEJ.md): its RRO table
/// (seeded generator with the public table's statistics, or the user's file), the benchmark's
/// baseline (PID at Ts + four notches at Tu = Ts/2) as a frequency-domain loop, the SMLC
/// plug-in on it with its exact period-to-period (Floquet) factor, and a dedicated,
/// allocation-free time-domain loop of the benchmark's fixed structure with its disturbances
/// and protocol metrics. Units: position in tracks (metrics in % of the track pitch), current
/// A, time s. Real-time: no (the loop is allocation-free but this is analysis code).
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "smlc/lti/lti.hpp"
#include "smlc/plant/ieej.hpp"

namespace smlc::ieej {

// --- RRO table -----------------------------------------------------------------------------

/// The public table's statistics (IEEJ.md): sigma (track) and the cumulative fraction of its
/// variance below each frequency (the rest up to the 13.2 kHz Nyquist frequency).
inline constexpr double kRroTableSigma = 0.0144;
inline constexpr std::array<double, 6> kRroBandEdgesHz = {500, 1000, 2000, 3000, 5000, 8000};
inline constexpr std::array<double, 6> kRroCumulativeFraction = {0.075, 0.28, 0.455,
                                                                 0.485, 0.64, 0.74};

/// A seeded table of 220 values (track) with exactly the public table's mean (0), sigma
/// (population, 0.0144) and variance fractions per band: each band's variance spread evenly
/// over its DFT bins (multiples of 120 Hz; a bin at an edge belongs to the band above it),
/// random phases from the seed.
[[nodiscard]] std::vector<double> generate_rro_table(std::uint64_t seed);

/// The user's table: a MATLAB .mat holding the variable RROSequence, a CSV (numbers separated
/// by commas, spaces or new lines; lines starting with # are comments) or a TOML file with
/// RROSequence = [...]; 220 finite values in tracks. Throws std::invalid_argument naming the
/// file, what was found and the rule (wrong length, missing variable, not numeric, non-finite).
[[nodiscard]] std::vector<double> load_rro_table(const std::filesystem::path& path);

/// The fraction of the variance of a 220-value table below each frequency (bins k 120 Hz with
/// k 120 < f), for reports and tests.
[[nodiscard]] std::vector<double> variance_fraction_below(const std::vector<double>& table,
                                                          const std::vector<double>& freqs_hz);

// --- the baseline loop (frequency domain) --------------------------------------------------

/// The PID at Ts: C(z) = (72 z^2 - 141.95 z + 70) / (1665 (z^2 - z)), A per track of e = -PES.
[[nodiscard]] StateSpace baseline_pid();
/// The four notches of IEEJ.md in series (N1..N4), at Tu.
[[nodiscard]] StateSpace baseline_notches();
/// The Ts-rate equivalent of a Tu-rate system driven by an input held over the two Tu steps of
/// each Ts sample and sampled at the start of each Ts sample: (A^2, (A + I) B, C, D). Exact at
/// the Ts instants (the loop closes only there, so it is LTI at Ts): no approximation.
[[nodiscard]] StateSpace held_ts_equivalent(const StateSpace& fast);
/// From the controller output (before the notches, held at Ts) to the PES at Ts: notches and
/// plant of case c at Tu, exact delay, as the Ts equivalent.
[[nodiscard]] StateSpace baseline_path(const IeejModel& m);
/// The loop L = C_pid G (negative unity feedback from PES).
[[nodiscard]] StateSpace baseline_loop(const IeejModel& m);

/// The baseline loop's figures as disk-drive servo engineers quote them: the crossover is the
/// lowest 0 dB crossing and the phase margin is taken there (the lightly damped resonances cross
/// 0 dB again above it: those crossings are in the gain margin and max |S|); the gain margin is
/// the minimum over every -180 degree crossing (1 Hz to Nyquist, 0.1 Hz grid refined by
/// bisection).
struct LoopSummary {
  double crossover_hz = 0;
  double phase_margin_deg = 0;  ///< at crossover_hz
  double gain_margin_db = 0;    ///< minimum over every -180 degree crossing
  double gm_freq_hz = 0;
  double max_sensitivity_db = 0;
  double max_sensitivity_hz = 0;
  bool stable = false;  ///< closed-loop poles inside the unit circle
};
[[nodiscard]] LoopSummary baseline_summary(const IeejModel& m);

/// The sensitivity S = 1/(1 + L) of case m at the given frequencies.
[[nodiscard]] ComplexVector baseline_sensitivity(const IeejModel& m, const Vector& freq_hz);

/// The repeatable disturbance of one revolution at the PES (table + the 1x..3x harmonics of
/// the seed's phases), track.
[[nodiscard]] std::vector<double> repeatable_runout(const std::vector<double>& table,
                                                    std::uint64_t seed, int case_number);

/// IEEJ.md's last section: the noise-free periodic steady-state RPEpp of the baseline (track)
/// and, for each cut-off, the RPEpp left if every repeatable component below it were cancelled
/// perfectly, as a fraction of the baseline's.
struct CancellationBound {
  double baseline_rpe_pp = 0;     ///< track
  std::vector<double> cutoff_hz;  ///< k 120 Hz, k = 0..110
  std::vector<double> factor;     ///< RPEpp with bins 1..k cancelled / baseline_rpe_pp
  /// Everything strictly below f_hz cancelled.
  [[nodiscard]] double factor_at(double f_hz) const;
};
[[nodiscard]] CancellationBound cancellation_bound(const IeejModel& m,
                                                   const std::vector<double>& runout);

// --- the SMLC plug-in on the baseline -------------------------------------------------------

/// The learning plug-in: w~ = sum_i c_i z_i(t) (hat basis of N functions on the revolution,
/// kernel of span sp), added to the PID output before the notches; learning signal s = the
/// PID's own output (so the map from w~ to s is the complementary sensitivity T),
/// c_i <- c_i - K_L dt z_i(t - lead dt) (-u_pid), each coefficient leaking at sigma.
struct PlugInConfig {
  int N = 50;
  double sp_over_h = 0.0;  ///< kernel span in knot spacings (0: Dirac kernel)
  int lead_samples = 3;
  double KL = 0.0;           ///< 1/s per unit z (K_L of Eq. 13 with s in A: 1/s)
  double leakage_per_s = 0;  ///< sigma
};
/// The tuned plug-in (docs/benchmark.md explains the choice).
[[nodiscard]] PlugInConfig tuned_plugin();

/// The regressor of every sector: z[k][a] for a = 0..active-1 and the first index, from the
/// SMLC kernel's own arithmetic (SlidingModeLearningController::regressor).
struct Regressor {
  int N = 0;
  int active = 0;
  std::vector<int> first;  ///< 220 x active indices
  std::vector<double> z;   ///< 220 x active values
};
[[nodiscard]] Regressor make_regressor(const PlugInConfig& p);

/// The exact period-to-period factor of the learning loop on case m: the spectral radius of the
/// monodromy matrix over one revolution of the linear periodic closed loop (Ts-equivalent
/// plant and notches, PID, N coefficients, lead, leakage). < 1: converges. -1 (no factor) when
/// the monodromy matrix leaves the double range or its eigenvalues do not converge.
[[nodiscard]] double plugin_floquet_factor(const IeejModel& m, const PlugInConfig& p);

// --- the time-domain protocol ---------------------------------------------------------------

struct RunOptions {
  int revolutions = 1000;
  std::uint64_t seed = 1;
  bool noise = true;      ///< sensor, force noise and flutter (false: repeatable only)
  bool harmonics = true;  ///< the 1x..3x runout
  bool keep_rpe = true;   ///< per-sector RPE and the NRPE spectrum in the result
};

struct CaseMetrics {
  int case_number = 0;
  std::string controller;
  bool stable = true;                        ///< no divergence in the simulation
  double nrpe_3sigma_pct = 0;                ///< %TP
  double rpe_pp_pct = 0;                     ///< %TP
  double pes_3sigma_pct = 0;                 ///< %TP
  std::array<double, 3> harmonic_amp_pct{};  ///< RPE at 1x, 2x, 3x (amplitude), %TP
  std::vector<double> rpe_pct;               ///< 220, %TP
  std::vector<double> nrpe_psd;  ///< 111 bins k 120 Hz: mean |DFT|^2 / 220 over revs, %TP^2
  int revolutions_used = 0;
};

/// One case of the benchmark with the baseline (plugin == nullptr) or the plug-in on it.
/// The noise streams depend on (seed, case) only, so both controllers see the same noise.
[[nodiscard]] CaseMetrics simulate_case(const IeejModel& m, const std::vector<double>& table,
                                        const PlugInConfig* plugin, const RunOptions& o);

/// The same runs, many cases at once on SIMD lanes (one case per lane, simulate_lanes(isa) cases
/// per group): each case's metrics are those of simulate_case, bit for bit, in the order of
/// `models`. isa: the version of the loop, as the batched engine's (smlc/batch/batch.hpp):
/// "avx512f", "avx2", "x86-64", or "" for batch::batch_isa() (SMLC_BATCH_ISA, else the best the
/// machine has). Throws std::invalid_argument for a version the machine (or build) cannot run.
[[nodiscard]] std::vector<CaseMetrics> simulate_cases(std::span<const IeejModel> models,
                                                      const std::vector<double>& table,
                                                      const PlugInConfig* plugin,
                                                      const RunOptions& o,
                                                      std::string_view isa = "");
/// Cases per lane group of simulate_cases: 8 (avx512f), 4 (avx2) or 2 (x86-64); "" as there.
[[nodiscard]] int simulate_lanes(std::string_view isa = "");

}  // namespace smlc::ieej

// --- the whole protocol (smlc benchmark ieej) -----------------------------------------------
namespace smlc::ieej {

struct BenchmarkOptions {
  std::vector<std::string> controllers{"baseline", "smlc"};  ///< baseline, smlc
  std::vector<int> cases;                                    ///< empty: 1..30
  int revolutions = 1000;
  std::string rro_table_file;  ///< "" = the generated table
  std::uint64_t seed = 1;
  int jobs = 0;  ///< 0: the hardware's thread count
  PlugInConfig plugin = tuned_plugin();
  /// The version of the lanes' loop (simulate_cases): "" = SMLC_BATCH_ISA, else the machine's
  /// best; the results do not depend on it.
  std::string isa;
};

struct BenchmarkRow {
  CaseMetrics metrics;
  double predicted_factor = -1;  ///< < 0: none (the baseline)
  LoopSummary loop;
};

struct BenchmarkResult {
  BenchmarkOptions options;
  std::vector<double> table;
  std::string table_source;                         ///< "generated" or the file
  std::vector<BenchmarkRow> rows;                   ///< case-major, controllers in order
  std::vector<CancellationBound> bounds;            ///< per case (cases order)
  std::vector<std::vector<double>> sensitivity_db;  ///< per case, on sensitivity_hz
  std::vector<double> sensitivity_hz;
  double wall_s = 0;
  int lanes = 0;    ///< cases per lane group of the time-domain runs
  std::string isa;  ///< the version of their loop that ran
};

/// Parses "1-30", "1,5,15", "1-5,15"; throws std::invalid_argument naming the text and rule.
[[nodiscard]] std::vector<int> parse_cases(const std::string& text);
/// Checks every option (every problem listed: key, value, rule); throws std::invalid_argument.
void validate(const BenchmarkOptions& o);
/// Runs every case for every controller on `jobs` threads; progress(done, total) after each task
/// (one case's loop analysis, or one controller's runs of a lane group of cases).
[[nodiscard]] BenchmarkResult run_benchmark(const BenchmarkOptions& o,
                                            const std::function<void(int, int)>& progress = {});
/// The table as printed: one line per case and controller, then mean and worst.
[[nodiscard]] std::string format_table(const BenchmarkResult& r);
/// The content of summary.json (schema_version 1): every case's row and each controller's
/// mean and worst, as text (JSON, 2-space indent, a final new line).
[[nodiscard]] std::string summary_json(const BenchmarkResult& r);
/// DIR/summary.json (schema_version 1), DIR/report.md and (plots) DIR/ieej.png.
void write_outputs(const BenchmarkResult& r, const std::filesystem::path& dir, bool plots);

}  // namespace smlc::ieej
