#pragma once
/// The paper's claims, each measured on its scenario and given a verdict (DESIGN.md section 6,
/// claims.json). The tests of label `paper` call the same assess_*() functions and assert their
/// numbers, so the report's verdicts and the tests cannot disagree. Real-time: no.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "smlc/reproduce/reproduce.hpp"

namespace smlc::reproduce {

enum class Verdict { kHolds, kHoldsWithOtherSetting, kDoesNotHold };
/// "holds" | "holds_with_other_setting" | "does_not_hold"
[[nodiscard]] const char* to_string(Verdict v) noexcept;

/// One row of claims.json and of the report's first table.
struct Claim {
  std::string claim;
  std::string scenario;
  std::string measured;  ///< the numbers, in words
  Verdict verdict = Verdict::kDoesNotHold;
  std::string why;
};

/// Learning-controller facts used by several claims.
struct LearnerFacts {
  std::string name;
  std::string status;           ///< "ok" | "diverged"
  double factor = 0;            ///< predicted convergence factor per period (Q = 0 linearisation)
  double phase_limit_hz = 0;    ///< where the map w~ -> K s leaves +-90 deg
  double basis_content_hz = 0;  ///< N / (2T)
  int N = 0;
  int lead_samples = 0;
  double natural_gain = 0;          ///< K_L h / K
  std::vector<double> ratio_to_pd;  ///< per-period RMS / PD's steady RMS, period 1 first
  std::optional<int> periods_to_1pct;
  std::optional<int> periods_to_10pct;
  double min_ratio = 0;   ///< smallest per-period ratio
  int min_period = 0;     ///< where (1-based)
  double last_ratio = 0;  ///< last complete period
};

/// Fig. 5: "PD cannot cope with the periodic disturbance".
struct PdCopeAssessment {
  double pd_steady_rms_um = 0;
  double pd_first_over_last = 0;  ///< period-1 RMS / last-period RMS (1: no improvement)
  double pd_60hz_um = 0;          ///< 60 Hz component of PD's error (steady window)
  double best_smlc_steady_rms_um = 0;
  std::string best_smlc;
  double pd_crossover_hz = 0, pd_phase_margin_deg = 0;  ///< at the first 0 dB crossing
  int pd_crossings = 0;
};
[[nodiscard]] PdCopeAssessment assess_pd_cannot_cope(const ScenarioResult& fig5);
[[nodiscard]] Claim claim_pd_cannot_cope(const PdCopeAssessment& a);

/// Fig. 5: "repetitive error eliminated after five learning periods" (below 1 % of PD's).
struct FivePeriodsAssessment {
  LearnerFacts paper;                ///< smlc_paper: N = 100, the paper's law
  LearnerFacts working;              ///< smlc: N = 25
  std::optional<LearnerFacts> lead;  ///< smlc_lead: N = 100 with phase lead
  double paper_ratio_at_5 = 0, working_ratio_at_5 = 0;
};
[[nodiscard]] FivePeriodsAssessment assess_five_periods(const ScenarioResult& fig5);
[[nodiscard]] Claim claim_five_periods(const FivePeriodsAssessment& a);

/// Fig. 6: "60 Hz component removed from the spectrum".
struct SpectrumAssessment {
  double pd_60hz_um = 0;
  double paper_60hz_db = 0;              ///< smlc_paper's 60 Hz component relative to PD's, dB
  double working_60hz_db = 0;            ///< smlc's
  double working_worst_harmonic_db = 0;  ///< the least attenuated disturbance harmonic
  std::string paper_status;
  double paper_steady_over_pd = 0;  ///< smlc_paper's steady RMS / PD's
};
[[nodiscard]] SpectrumAssessment assess_spectrum(const ScenarioResult& fig6);
[[nodiscard]] Claim claim_spectrum(const SpectrumAssessment& a);

/// Fig. 7: "robust to white noise, convergence not degraded".
struct NoiseAssessment {
  double input_noise_std_a = 0, measurement_noise_std_um = 0;
  /// Superposition check (Q = 0: the loop is linear): max |e_noise - e_noise_only - e_clean|
  /// over max |e_clean|, on the recorded traces of smlc.
  double superposition_error = 0;
  /// Per-period RMS (recorded samples) of smlc's repetitive error with noise (e_noise -
  /// e_noise_only) and without noise, over PD's steady RMS without noise; period 1 first.
  std::vector<double> repetitive_noise, repetitive_clean;
  std::optional<int> periods_to_1pct_noise, periods_to_1pct_clean;
  double total_rms_pd_um = 0, total_rms_smlc_um = 0;      ///< steady RMS with noise
  double nrpe_3sigma_pd_um = 0, nrpe_3sigma_smlc_um = 0;  ///< with noise
  double pd_u_rms_a = 0;                                  ///< control effort with noise
};
[[nodiscard]] NoiseAssessment assess_noise(const ScenarioResult& fig7);
[[nodiscard]] Claim claim_noise(const NoiseAssessment& a);

/// Fig. 8: "the lower the disturbance frequency, the faster the convergence".
struct FrequencyRow {
  double f0_hz = 0;
  LearnerFacts paper, working;
  double pd_steady_rms_um = 0;
};
struct FrequencyAssessment {
  std::vector<FrequencyRow> rows;  ///< ascending f0
  /// The paper setting's periods to 10 % of PD (nullopt: never) are non-decreasing in f0.
  bool paper_monotone = false;
  bool working_all_converge = false;
};
[[nodiscard]] FrequencyAssessment assess_frequency(const ScenarioResult& fig8);
[[nodiscard]] Claim claim_frequency(const FrequencyAssessment& a);

/// Figs. 12-13: "at 1 kHz the learning degrades with disturbance frequency" (fixed K_L).
struct DegradeRow {
  std::string run;
  double f0_hz = 0;
  int io_delay_samples = 0;
  LearnerFacts paper;
  double pd_steady_rms_um = 0;
};
struct DegradeAssessment {
  std::vector<DegradeRow> rows;
  /// Per I/O delay, the last-period ratio to PD increases with f0.
  bool degrades_no_delay = false, degrades_with_delay = false;
  bool lowest_best_with_delay = false;  ///< with the delay, every higher f0 is worse than 1 Hz
};
[[nodiscard]] DegradeAssessment assess_degrade(const ScenarioResult& fig13);
[[nodiscard]] Claim claim_degrade(const DegradeAssessment& a);

/// Section 4: "200 Hz with N = 100 needs at least 20 kHz".
struct RateAssessment {
  double support_s = 0;  ///< d = 2T/N
  bool implementable_20k = false, implementable_10k = false;
  std::string refusal_10k;  ///< validation's message without allow_undersampled_basis
  LearnerFacts paper_20k, paper_10k, working_20k, working_10k;
};
[[nodiscard]] RateAssessment assess_rate(const ScenarioResult& sec4);
[[nodiscard]] Claim claim_rate(const RateAssessment& a);

/// Every claim whose scenarios are among `results` (in the order).
[[nodiscard]] std::vector<Claim> evaluate_claims(const std::vector<ScenarioResult>& results);

/// claims.json text: a list of {claim, scenario, measured, verdict, why}.
[[nodiscard]] std::string claims_json(const std::vector<Claim>& claims);
/// The claim table as plain text for a terminal.
[[nodiscard]] std::string claims_table_text(const std::vector<Claim>& claims);

/// DIR/report.md text: the claim table, then a section per figure with its images.
[[nodiscard]] std::string report_markdown(const std::vector<ScenarioResult>& results,
                                          const std::vector<Claim>& claims);

/// Extra tables the plots read, computed here (relative path under DIR, CSV text): the fig7
/// repeatable error per window, the fig8 / fig13 convergence tables.
[[nodiscard]] std::vector<std::pair<std::string, std::string>> plot_tables(
    const std::vector<ScenarioResult>& results);
/// The same for one scenario (none for most).
[[nodiscard]] std::vector<std::pair<std::string, std::string>> plot_tables(
    const ScenarioResult& result);

/// Facts of learning controller `name` in run r (throws std::invalid_argument when absent).
[[nodiscard]] LearnerFacts learner_facts(const RunResult& r, const std::string& name);

}  // namespace smlc::reproduce
