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

enum class Verdict { kHolds, kHoldsWithOtherSetting, kDoesNotHold, kNotTested };
/// "holds" | "holds_with_other_setting" | "does_not_hold" | "not_tested"
[[nodiscard]] const char* to_string(Verdict v) noexcept;

/// One row of claims.json and of the report's first table. `criterion` is the test the
/// verdict applies, written before any number (docs/reproduction.md, "Criteria").
struct Claim {
  std::string claim;
  std::string scenario;
  std::string criterion;
  std::string measured;  ///< the numbers, in words
  Verdict verdict = Verdict::kDoesNotHold;
  std::string why;
};

/// Learning-controller facts used by several claims. Every number comes from undecimated
/// signals (the simulator's per-period and steady-window metrics).
struct LearnerFacts {
  std::string name;
  std::string status;           ///< "ok" | "diverged"
  double factor = 0;            ///< predicted convergence factor per period (Q = 0 linearisation)
  double phase_limit_hz = 0;    ///< where the map w~ -> K s leaves +-90 deg
  double basis_content_hz = 0;  ///< N / (2T)
  int N = 0;
  int lead_samples = 0;
  double Q = 0;                     ///< switching gain, A (0: the linear reference)
  double boundary_layer = 0;        ///< phi of sat(s / phi), um/s (0: sgn)
  double natural_gain = 0;          ///< K_L h / K
  std::vector<double> ratio_to_pd;  ///< per-period RMS / PD's steady RMS, period 1 first
  std::optional<int> periods_to_1pct;
  std::optional<int> periods_to_10pct;
  double min_ratio = 0;   ///< the floor: smallest per-period ratio
  int min_period = 0;     ///< where (1-based)
  double last_ratio = 0;  ///< last complete period (inf when the run diverged)
  /// The error grows after its floor: the last period's ratio is above twice the floor (or the
  /// run diverged).
  bool grows_after_floor = false;
  double steady_rms_um = 0;  ///< over the steady window (NaN when not available)
  double u_rms_a = 0;        ///< control current RMS over the steady window
};

/// Fig. 5: "PD cannot cope with the periodic disturbance".
struct PdCopeAssessment {
  double pd_steady_rms_um = 0;
  double pd_first_over_last = 0;       ///< period-1 RMS / last-period RMS (1: no improvement)
  double pd_60hz_um = 0;               ///< 60 Hz component of PD's error (steady window)
  double best_smlc_steady_rms_um = 0;  ///< the best full-law (Q > 0) learner
  std::string best_smlc;
  double pd_crossover_hz = 0, pd_phase_margin_deg = 0;             ///< at the first 0 dB crossing
  double pd_min_phase_margin_deg = 0, pd_min_phase_margin_hz = 0;  ///< smallest over crossings
  int pd_crossings = 0;
};
[[nodiscard]] PdCopeAssessment assess_pd_cannot_cope(const ScenarioResult& fig5);
[[nodiscard]] Claim claim_pd_cannot_cope(const PdCopeAssessment& a);

/// Fig. 5: "repetitive error eliminated after five learning periods" (below 1 % of PD's), and
/// the findings beside it: N = 100, the switching term's chattering, the boundary layer.
struct FivePeriodsAssessment {
  LearnerFacts working;                              ///< smlc: N = 25, the paper's full law (Q > 0)
  LearnerFacts paper;                                ///< smlc_paper: N = 100, full law
  std::optional<LearnerFacts> working_q0, paper_q0;  ///< the same with Q = 0
  std::optional<LearnerFacts> boundary;              ///< smlc_bl: N = 25, sat(s / phi)
  std::optional<LearnerFacts> lead;                  ///< smlc_lead: N = 100 with phase lead (Q = 0)
  double pd_steady_rms_um = 0;
  /// Chattering of smlc against smlc_q0 over the steady window: sqrt(max(0, a^2 - b^2)) of
  /// their RMS (the two are uncorrelated: smlc_q0's floor is the learned residual).
  double chatter_e_rms_um = 0, chatter_u_rms_a = 0;
  double chatter_peak_hz = 0;  ///< the PSD peak of smlc's error above the disturbance harmonics
  double chatter_peak_over_q0_db = 0;  ///< smlc's PSD over smlc_q0's there
};
[[nodiscard]] FivePeriodsAssessment assess_five_periods(const ScenarioResult& fig5);
[[nodiscard]] Claim claim_five_periods(const FivePeriodsAssessment& a);
[[nodiscard]] Claim claim_paper_n100(const FivePeriodsAssessment& a);
[[nodiscard]] Claim claim_chattering(const FivePeriodsAssessment& a);
[[nodiscard]] Claim claim_boundary_layer(const FivePeriodsAssessment& a);

/// Fig. 6: "60 Hz component removed from the spectrum".
struct SpectrumRow {
  std::string name;
  std::string status;
  double f0_db = 0;              ///< its 60 Hz component relative to PD's, dB (NaN if diverged)
  double worst_harmonic_db = 0;  ///< the least attenuated disturbance harmonic, dB re PD's
  double steady_over_pd = 0;     ///< total steady RMS / PD's
};
struct SpectrumAssessment {
  double pd_60hz_um = 0;
  std::vector<SpectrumRow> full_law;  ///< the Q > 0 learners (smlc, smlc_paper, ...)
};
[[nodiscard]] SpectrumAssessment assess_spectrum(const ScenarioResult& fig6);
[[nodiscard]] Claim claim_spectrum(const SpectrumAssessment& a);
[[nodiscard]] Claim claim_spectrum_all_harmonics(const SpectrumAssessment& a);

/// Fig. 7: "robust to white noise" and "convergence not degraded", judged on the full-law SMLC
/// against the PD with noise. All from undecimated signals.
struct NoiseAssessment {
  double input_noise_std_a = 0, measurement_noise_std_um = 0;
  double total_rms_pd_um = 0, total_rms_smlc_um = 0;      ///< steady RMS with noise
  double rpe_pp_pd_um = 0, rpe_pp_smlc_um = 0;            ///< repeatable part, with noise
  double nrpe_3sigma_pd_um = 0, nrpe_3sigma_smlc_um = 0;  ///< with noise
  double total_rms_q0_um = 0, nrpe_3sigma_q0_um = 0;      ///< smlc_q0 with noise
  double pd_u_rms_a = 0;                                  ///< control effort with noise
  /// Per-period RMS (every sample) of the error the disturbance adds with noise present,
  /// e(noise) - e(noise alone), and of the error without noise, over PD's steady RMS without
  /// noise; period 1 first. For smlc (Q > 0) and smlc_q0 (Q = 0: exactly the repeatable part).
  std::vector<double> repetitive_noise, repetitive_clean;
  std::vector<double> repetitive_noise_q0, repetitive_clean_q0;
  std::optional<int> periods_to_1pct_noise, periods_to_1pct_clean;
  std::optional<int> periods_to_1pct_noise_q0, periods_to_1pct_clean_q0;
};
[[nodiscard]] NoiseAssessment assess_noise(const ScenarioResult& fig7);
[[nodiscard]] Claim claim_noise(const NoiseAssessment& a);
[[nodiscard]] Claim claim_noise_convergence(const NoiseAssessment& a);

/// Fig. 8: "the lower the disturbance frequency, the faster the convergence".
struct FrequencyRow {
  double f0_hz = 0;
  LearnerFacts paper, working;                       ///< full law (Q > 0)
  std::optional<LearnerFacts> paper_q0, working_q0;  ///< linear references
  double pd_steady_rms_um = 0;
  /// The tuned setting's largest disturbance-harmonic component over PD's, and where.
  double working_worst_harmonic_ratio = 0, working_worst_harmonic_hz = 0;
};
struct FrequencyAssessment {
  std::vector<FrequencyRow> rows;  ///< ascending f0
  /// Criterion C8 per setting: every f0 reaches a floor below 10 % of PD's without growing
  /// after it, and the period from which it stays below 10 % is non-decreasing in f0.
  bool paper_meets = false, working_meets = false;
  bool paper_all_converge = false, working_all_converge = false;  ///< the first half of C8
};
[[nodiscard]] FrequencyAssessment assess_frequency(const ScenarioResult& fig8);
[[nodiscard]] Claim claim_frequency(const FrequencyAssessment& a);
[[nodiscard]] Claim claim_frequency_harmonics(const FrequencyAssessment& a);

/// Fig. 12: "in the presence of 1 Hz disturbance the proposed method outperforms the PD".
struct ExperimentRow {
  std::string run;
  int io_delay_samples = 0;
  LearnerFacts paper;  ///< smlc_paper: full law
  std::optional<LearnerFacts> paper_q0;
  double pd_steady_rms_um = 0;
  double pd_phase_margin_deg = 0, pd_gain_margin_db = 0;
};
struct ExperimentAssessment {
  std::vector<ExperimentRow> rows;
};
[[nodiscard]] ExperimentAssessment assess_experiment(const ScenarioResult& fig12);
[[nodiscard]] Claim claim_experiment(const ExperimentAssessment& a);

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
  /// Per I/O delay, criterion C13: the last-period ratio to PD strictly increases with f0.
  bool degrades_no_delay = false, degrades_with_delay = false;
};
[[nodiscard]] DegradeAssessment assess_degrade(const ScenarioResult& fig13);
/// One row per assumed I/O delay (0 and 1 sample), the same criterion.
[[nodiscard]] Claim claim_degrade(const DegradeAssessment& a, int io_delay_samples);

/// Section 4: "200 Hz with N = 100 needs at least 20 kHz", split.
struct RateAssessment {
  double support_s = 0;  ///< d = 2T/N
  bool implementable_20k = false, implementable_10k = false, implementable_11k = false;
  std::string refusal_10k, refusal_11k;  ///< validation's message without the allow option
  LearnerFacts paper_20k, paper_10k, working_20k, working_10k;
  std::optional<LearnerFacts> paper_11k, working_11k;
  /// Every N = 100 learner (smlc_paper and the smlc_n100_* grid) per rate.
  std::vector<LearnerFacts> grid_20k, grid_10k, grid_11k;
  double pd_phase_margin_11k_deg = 0, pd_gain_margin_11k_db = 0;
};
[[nodiscard]] RateAssessment assess_rate(const ScenarioResult& sec4);
[[nodiscard]] Claim claim_rate_implementable(const RateAssessment& a);
[[nodiscard]] Claim claim_rate_sufficient(const RateAssessment& a);
[[nodiscard]] Claim claim_rate_remedy(const RateAssessment& a);
[[nodiscard]] Claim claim_rate_table1(const RateAssessment& a);

/// Section 4's alternative: a Fourier-series basis (ref. [4]).
[[nodiscard]] Claim claim_fourier_basis();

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
