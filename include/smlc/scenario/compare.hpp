#pragma once
/// `smlc compare`: the learning controllers of one scenario side by side on the same loop
/// (issue 14, docs/controllers.md "The comparison"). Every controller of the scenario (or those
/// named) is run with its own tuning (the scenario's gains; rc*, afc* tuned by their own
/// analysis when not given) and measured by the same rules:
///   - periods_to_10pct / 1pct: the noise-free run (every noise source set to 0): the 1-based
///     period from which the period RMS of the PES (e plus the sensor-side runout: what the
///     learning cancels; e itself without sensor-side signals) stays below 10 % / 1 % of
///     period 1's;
///   - residual_rms_um: that run's PES RMS over its last 3 periods (the deterministic residual);
///   - rpe_pp_um, nrpe_3sigma_um: the scenario as given (noise included), the repeatable /
///     non-repeatable split of the PES (DESIGN.md section 7);
///   - s_ratio_max / s_ratio_mean: the noise-only run (every disturbance and runout amplitude
///     set to 0, the same noise seed): sqrt(PSD / PSD of the baseline) at the Welch bins at
///     least f0/4 from every multiple of f0 (between the harmonics), max and mean: the
///     amplification of non-repeatable error (the waterbed);
///   - mismatch_*: the noise-free run with the disturbance's f0 x (1 + delta), delta = 0.1, 1,
///     5 %, every controller keeping its period: the RMS of the last 3 periods / the
///     baseline's there (a runout table, one value per sector, is left out: it needs whole
///     samples per period; the runout's harmonics follow f0);
///   - perturbed: the noise-free run on a perturbed plant (vcm: k x 1.25, f1 and f2 x 0.9;
///     ieej_v1: another case), the gains kept: the same ratio (null: diverged);
///   - state_bytes: the learned state (RC: N + m + 1 values, AFC: 2 per harmonic, SMLC: N
///     coefficients; the baseline 0);
///   - ns_per_step: a timing loop of the controller's step() (machine-dependent: kept out of
///     compare.csv and in compare.json's "timing_machine_dependent").
/// The variant runs reload the resolved scenario (to_toml), so tuned gains are kept.
/// Real-time: no.
#include <optional>
#include <string>
#include <vector>

#include "smlc/scenario/scenario.hpp"

namespace smlc::scenario {

struct CompareRow {
  std::string name;
  std::string kind;  ///< baseline | smlc | rc | afc
  std::string status = "ok";
  std::optional<int> periods_to_10pct, periods_to_1pct;
  std::optional<double> residual_rms_um, steady_rms_um, rpe_pp_um, nrpe_3sigma_um;
  std::optional<double> s_ratio_max, s_ratio_mean;
  std::vector<std::optional<double>> mismatch;  ///< one per CompareOptions::mismatch
  std::optional<double> perturbed;
  std::size_t state_bytes = 0;
  double ns_per_step = 0;  ///< machine-dependent
  std::string tuning;      ///< the gains used, as a short text
};

struct CompareOptions {
  std::vector<std::string> controllers;  ///< empty: all; the baseline is always kept
  std::vector<double> mismatch{0.001, 0.01, 0.05};
  std::vector<std::string> perturb;  ///< overrides of the perturbed run (empty: the default)
  bool timing = true;                ///< run the timing loop
  std::int64_t timing_steps = 200000;
};

struct CompareResult {
  std::string scenario;
  std::string baseline;
  std::vector<std::string> perturb;  ///< as applied
  std::vector<double> mismatch;
  std::vector<CompareRow> rows;                    ///< the baseline first, then in scenario order
  std::vector<std::vector<double>> period_rms_um;  ///< noise-free run, per row
};

/// Runs the comparison. Throws std::invalid_argument (bad input: an unknown controller, no
/// baseline lti/pd controller) and std::runtime_error (a variant that cannot be loaded).
[[nodiscard]] CompareResult compare(const Scenario& s, const CompareOptions& options = {});

/// The table as printed, compare.csv (no timing), compare.json (timing apart), and the
/// per-period RMS table the plot reads.
[[nodiscard]] std::string compare_table(const CompareResult& r);
[[nodiscard]] std::string compare_csv(const CompareResult& r);
[[nodiscard]] std::string compare_json(const CompareResult& r);
[[nodiscard]] std::string compare_periods_csv(const CompareResult& r);

/// Several comparisons of the same controllers (`smlc compare --all-cases`: the IEEJ cases),
/// summarised: for each controller (the rows of the first), the median, min and max over the
/// cases of resid_um, RPEpp_um, NRPE3s_um, each also relative to the same case's baseline
/// (resid/b, RPE/b, NRPE/b), S/Sb_max, the mismatch columns and perturbed; a value absent
/// ('-', e.g. a diverged perturbed run) is left out and counted in a note. `labels` name the
/// cases in the title (e.g. "1..30").
[[nodiscard]] std::string compare_cases_table(const std::vector<CompareResult>& cases,
                                              const std::string& labels);

}  // namespace smlc::scenario
