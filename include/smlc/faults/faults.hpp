#pragma once
/// Fault cases of issue 7 (docs/robustness.md): the faults a drive meets, each run with the PD
/// of Section 3 and the SMLC side by side on the paper's VCM (Eq. 22, Table 1, Pade(3)) at
/// 100 kHz under d1 of Eq. (23) at 60 Hz, with a pass criterion written beside it.
///
/// The scenario format has no events (dropout, outlier, a limit lifted at run time, a period
/// update, a disturbance step), so the cases are built in C++ on the simulator's own closed loop
/// (sim/closed_loop.hpp: the timing convention of DESIGN.md section 4), its disturbance
/// generators and the kernel controllers. Gains: the working setting of DESIGN.md section 3
/// and scenarios/fig5.toml: PD K = 3.383e-5 A/(um/s), Lambda = 1466 1/s (crossover ~755 Hz,
/// PM ~46 deg); SMLC with the same K, Lambda, N = 25, sp = 1.5 h, K_L = 0.1 A/um
/// (K_L h / K = 1.97).
///
/// Every case returns a FaultRow: what was injected, what each controller did (with numbers),
/// the criterion, the measured numbers, pass or fail, and the command that reproduces it
/// (`smlc faults --only <id>`). Real-time: no.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace smlc::faults {

/// One row of docs/robustness.md.
struct FaultRow {
  std::string id;         ///< stable identifier (`smlc faults --only <id>`)
  std::string title;      ///< short name of the fault class
  std::string injected;   ///< what was injected
  std::string pd;         ///< what the PD did
  std::string smlc;       ///< what the SMLC did
  std::string criterion;  ///< the pass criterion
  std::string measured;   ///< the measured numbers the criterion is checked on
  bool pass = false;
  std::string command;  ///< the command that reproduces the row
  /// The measured numbers by name (units in the names), for tests.
  std::map<std::string, double> values;
};

/// Options of the runs.
struct FaultOptions {
  /// Samples of the long run (issue 7: 1e9 = 1e4 s at 100 kHz).
  std::int64_t long_run_samples = 1'000'000'000;
  /// The smlc executable for the command-line rows ("" = those rows are skipped).
  std::string cli_path;
  /// The source tree (fuzz corpus, scenarios) ("" = rows needing it are skipped).
  std::string source_dir;
  /// A scratch folder for the file rows ("" = a fresh folder under the system temp dir).
  std::string scratch_dir;
};

/// A registered case: its id and the function that runs it.
struct FaultCase {
  std::string id;
  std::string title;
  bool slow = false;  ///< excluded from `smlc faults` unless asked for (the long run)
  std::function<std::vector<FaultRow>(const FaultOptions&)> run;
};

/// Every case, in table order.
[[nodiscard]] const std::vector<FaultCase>& fault_cases();

/// Runs the cases whose id (or row id) starts with one of `only` (empty: every case that is not
/// slow). Throws std::invalid_argument naming an id that matches nothing.
[[nodiscard]] std::vector<FaultRow> run_faults(const std::vector<std::string>& only,
                                               const FaultOptions& options);

/// The Markdown table of docs/robustness.md (with its header text and the way to regenerate).
[[nodiscard]] std::string robustness_markdown(const std::vector<FaultRow>& rows,
                                              const std::string& generated_by);

// --- the individual cases (each returns one row per variant)

/// Sensor dropout: NaN measurement for `samples` consecutive samples after convergence.
[[nodiscard]] FaultRow sensor_dropout(int samples);
/// Encoder glitch: single-sample outliers of 100x the PD's steady peak track error.
[[nodiscard]] FaultRow encoder_glitch();
/// Actuator saturation at limit_fraction x the disturbance peak for 20 periods, then lifted.
[[nodiscard]] FaultRow actuator_saturation(double limit_fraction = 0.8);
/// Period mismatch: the disturbance runs at 60 (1 + mismatch) Hz, the controller assumes 60 Hz;
/// then an index pulse tells it the true period (change_period at run time).
[[nodiscard]] FaultRow period_mismatch(double mismatch);
/// Slow period drift (spindle speed variation) with and without a period update every period.
[[nodiscard]] FaultRow period_drift();
/// Sudden disturbance change after convergence: amplitude step (x2) or phase jump (pi/2 rad).
[[nodiscard]] FaultRow disturbance_amplitude_step();
[[nodiscard]] FaultRow disturbance_phase_jump();
/// Plant variation: resonances x (1 + resonance_shift), gain x (1 + gain_shift), learning
/// designed on the nominal plant; prediction by the convergence analysis, confirmed by
/// simulation. Two learning settings: the working N = 25 and N = 34 near the phase limit.
[[nodiscard]] std::vector<FaultRow> plant_variation();
/// Restored learned state on a changed period or plant (save, then restore into changed
/// controllers); `scratch_dir` receives the files.
[[nodiscard]] std::vector<FaultRow> restored_state(const std::string& scratch_dir);
/// The long run: phase drift, coefficient drift under measurement noise, memory.
[[nodiscard]] FaultRow long_run(std::int64_t samples);
/// The cost of leakage under measurement noise (short runs, with and without leakage).
[[nodiscard]] FaultRow leakage_cost();

/// Issue 17, outputs (src/faults/output_cases.cpp): learned-state files with out-of-range
/// values (library), and with `cli_path`: names that are paths, a full device under the .mat,
/// two runs into one folder, SIGINT/SIGTERM during run/reproduce/sweep, a FIFO as the scenario.
/// `scratch_dir` receives the files (and the tmpfs mounts, when this process may mount).
/// `only`: one group ("learned", "names", "mat", "unit", "signals", "fifo"; "" = all).
[[nodiscard]] std::vector<FaultRow> output_rows(const FaultOptions& options,
                                                const std::string& scratch_dir,
                                                const std::string& only = "");

}  // namespace smlc::faults
