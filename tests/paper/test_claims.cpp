// The paper's claims, one test per claim, each on its scenario (scenarios/*.toml), through the
// same assess_*() functions that give smlc reproduce its verdicts (src/reproduce/claims.cpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "smlc/reproduce/claims.hpp"
#include "smlc/reproduce/reproduce.hpp"

namespace {

using namespace smlc::reproduce;

// The verdicts measured on this plant (docs/reproduction.md); each test also checks that its
// verdict is its criterion applied to the assessed numbers.
// Five periods: the full law's floor is its chattering, 0.966 % of PD's, reached at period 6.
constexpr Verdict kExpectFivePeriods = Verdict::kHoldsWithOtherSetting;
// Chattering 0.967 % of PD's error: just inside the criterion's 1 %.
constexpr Verdict kExpectChattering = Verdict::kHolds;
constexpr Verdict kExpectBoundaryLayer = Verdict::kHolds;
constexpr Verdict kExpectAllHarmonics = Verdict::kHolds;
constexpr Verdict kExpectNoiseRobust = Verdict::kDoesNotHold;
constexpr Verdict kExpectNoiseConvergence = Verdict::kHolds;
constexpr Verdict kExpectFrequency = Verdict::kHoldsWithOtherSetting;
constexpr Verdict kExpectDegradeNoDelay = Verdict::kHolds;
constexpr Verdict kExpectDegradeDelay = Verdict::kDoesNotHold;
constexpr Verdict kExpectTable1 = Verdict::kHolds;
namespace fs = std::filesystem;

const fs::path kScenarios = fs::path(SMLC_SOURCE_DIR) / "scenarios";

// Each scenario runs once per test binary (fig5 serves two claims).
const ScenarioResult& result(const std::string& id) {
  static std::map<std::string, ScenarioResult> cache;
  auto it = cache.find(id);
  if (it == cache.end()) {
    it = cache.emplace(id, run_paper_scenario(kScenarios / (id + ".toml"))).first;
  }
  return it->second;
}

// Section 3, Fig. 5: "the PD controller cannot cope with the disturbance".
TEST(PaperClaims, Fig5PdCannotCope) {
  const PdCopeAssessment a = assess_pd_cannot_cope(result("fig5"));
  // The PD loop is LTI: after the first period's transient every period repeats; 2 % covers
  // that start transient in period 1.
  EXPECT_NEAR(a.pd_first_over_last, 1.0, 0.02);
  EXPECT_GT(a.pd_steady_rms_um, 10 * a.best_smlc_steady_rms_um);  // the criterion
  EXPECT_EQ(a.best_smlc, "smlc");  // the full law with sgn(s): N = 100 diverges
  // The gains' design point (scenario comment): first 0 dB crossing at 758.5 Hz with a phase
  // margin of 46.25 deg, five crossings in all (SciPy: 758.5 Hz, 46.25 deg; tests/paper has no
  // oracle run, the numbers are from /usr/bin/python3 with scipy.signal.cont2discrete on the
  // same Pade(3) plant). 1 Hz / 0.2 deg: the crossing is found by root finding on a 4000-point
  // grid, SciPy's on a 400 001-point grid.
  EXPECT_NEAR(a.pd_crossover_hz, 758.5, 1.0);
  EXPECT_NEAR(a.pd_phase_margin_deg, 46.25, 0.2);
  EXPECT_EQ(a.pd_crossings, 5);
  EXPECT_EQ(claim_pd_cannot_cope(a).verdict, Verdict::kHolds);
}

// Section 3, Fig. 5: "the repetitive tracking error ... is eliminated after five learning
// periods", with the paper's full law (Q > 0), and the findings beside it.
TEST(PaperClaims, Fig5FiveLearningPeriods) {
  const FivePeriodsAssessment a = assess_five_periods(result("fig5"));
  // The full law runs with Q > 0; the *_q0 references with Q = 0.
  EXPECT_GT(a.working.Q, 0.0);
  EXPECT_GT(a.paper.Q, 0.0);
  ASSERT_TRUE(a.working_q0 && a.paper_q0 && a.boundary && a.lead);
  EXPECT_EQ(a.working_q0->Q, 0.0);
  EXPECT_GT(a.boundary->boundary_layer, 0.0);
  // The linear reference learns in <= 5 periods (criterion of the row).
  ASSERT_TRUE(a.working_q0->periods_to_1pct.has_value());
  EXPECT_LE(*a.working_q0->periods_to_1pct, 5);
  EXPECT_LT(a.working.factor, 1.0);
  const Claim c = claim_five_periods(a);
  // The verdict is the criterion applied: the full law meets it or not.
  const bool full_law =
      (a.working.periods_to_1pct && *a.working.periods_to_1pct <= 5) ||
      (a.paper.status == "ok" && a.paper.periods_to_1pct && *a.paper.periods_to_1pct <= 5);
  EXPECT_EQ(c.verdict, full_law ? Verdict::kHolds : Verdict::kHoldsWithOtherSetting);
  EXPECT_EQ(c.verdict, kExpectFivePeriods) << c.measured;
  EXPECT_FALSE(c.criterion.empty());
}

// Extra: N = 100 (the paper's experimental N) diverges at 60 Hz / 100 kHz, after a floor.
TEST(PaperClaims, Fig5PaperNDiverges) {
  const FivePeriodsAssessment a = assess_five_periods(result("fig5"));
  EXPECT_GT(a.paper.factor, 1.0);
  EXPECT_GT(a.paper.basis_content_hz, a.paper.phase_limit_hz);
  EXPECT_TRUE(a.paper.grows_after_floor);
  EXPECT_GE(a.paper.min_period, 5);  // it first looks converged
  ASSERT_TRUE(a.lead && a.lead->periods_to_1pct);
  EXPECT_LT(a.lead->factor, 1.0);  // the phase lead rescues it
  EXPECT_LE(*a.lead->periods_to_1pct, 10);
  EXPECT_EQ(claim_paper_n100(a).verdict, Verdict::kDoesNotHold);
}

// Extra: the chattering of sgn(s) and the boundary-layer remedy.
TEST(PaperClaims, Fig5ChatteringAndBoundaryLayer) {
  const FivePeriodsAssessment a = assess_five_periods(result("fig5"));
  // Chattering is measured (a spectral peak above the disturbance harmonics, well above the
  // Q = 0 run's there) and stated against the criterion's 1 % of PD.
  EXPECT_GT(a.chatter_peak_hz, 240.0);
  EXPECT_GT(a.chatter_peak_over_q0_db, 10.0);
  EXPECT_GT(a.chatter_u_rms_a, 0.0);
  const Claim ch = claim_chattering(a);
  EXPECT_EQ(ch.verdict, a.chatter_e_rms_um < 0.01 * a.pd_steady_rms_um ? Verdict::kHolds
                                                                       : Verdict::kDoesNotHold);
  EXPECT_EQ(ch.verdict, kExpectChattering) << ch.measured;
  const Claim bl = claim_boundary_layer(a);
  EXPECT_EQ(bl.verdict, kExpectBoundaryLayer) << bl.measured;
}

// Section 3, Fig. 6: "error component due to fundamental frequency 60 Hz has been removed".
TEST(PaperClaims, Fig6SixtyHertzRemoved) {
  const SpectrumAssessment a = assess_spectrum(result("fig6"));
  ASSERT_GE(a.full_law.size(), 2u);  // smlc and smlc_paper, both Q > 0
  bool any = false;
  for (const SpectrumRow& r : a.full_law) any = any || r.f0_db <= -40.0;
  EXPECT_TRUE(any);  // the criterion: 40 dB below PD's
  EXPECT_EQ(claim_spectrum(a).verdict, Verdict::kHolds);
  // The extra row (every harmonic and the total): N = 100 is diverging, its total above PD's.
  for (const SpectrumRow& r : a.full_law) {
    if (r.name == "smlc_paper") {
      EXPECT_GT(r.steady_over_pd, 1.0);
    }
  }
  EXPECT_EQ(claim_spectrum_all_harmonics(a).verdict, kExpectAllHarmonics)
      << claim_spectrum_all_harmonics(a).measured;
}

// Section 3, Fig. 7: "robust in the presence of white noise and the repetitive error
// convergence capability is not degraded", judged on SMLC against PD with the noise.
TEST(PaperClaims, Fig7Noise) {
  const NoiseAssessment a = assess_noise(result("fig7"));
  EXPECT_EQ(a.input_noise_std_a, 0.005);
  EXPECT_EQ(a.measurement_noise_std_um, 2.0);
  // Undecimated: the Q = 0 reference without noise is fig5's smlc_q0 (same configuration), so
  // its periods to 1 % are fig5's exactly (with 1-in-50 traces they differed: 4 against 3).
  const FivePeriodsAssessment f5 = assess_five_periods(result("fig5"));
  ASSERT_TRUE(f5.working_q0 && a.periods_to_1pct_clean_q0);
  EXPECT_EQ(*a.periods_to_1pct_clean_q0, *f5.working_q0->periods_to_1pct);
  // With Q = 0 superposition holds: with and without noise agree (this is no test of
  // robustness, any linear loop has it; it checks the split).
  ASSERT_TRUE(a.periods_to_1pct_noise_q0.has_value());
  EXPECT_EQ(*a.periods_to_1pct_noise_q0, *a.periods_to_1pct_clean_q0);
  // The robustness criterion applied.
  const Claim r = claim_noise(a);
  const bool holds = a.total_rms_smlc_um < a.total_rms_pd_um && a.rpe_pp_smlc_um < a.rpe_pp_pd_um &&
                     a.nrpe_3sigma_smlc_um <= 1.1 * a.nrpe_3sigma_pd_um;
  EXPECT_EQ(r.verdict, holds ? Verdict::kHolds : Verdict::kDoesNotHold);
  EXPECT_EQ(r.verdict, kExpectNoiseRobust) << r.measured;
  EXPECT_EQ(claim_noise_convergence(a).verdict, kExpectNoiseConvergence)
      << claim_noise_convergence(a).measured;
}

// Section 3, Fig. 8: "the lower the disturbance frequency is, the faster the tracking error
// converges" (1 kHz): floors and late growth, not periods-to-10 % of diverging loops.
TEST(PaperClaims, Fig8LowerFrequencyConvergesFaster) {
  const FrequencyAssessment a = assess_frequency(result("fig8"));
  ASSERT_GE(a.rows.size(), 5u);
  EXPECT_LT(a.rows.front().paper.factor, 1.0);  // 1 Hz converges with the fixed KL
  for (std::size_t i = 1; i < a.rows.size(); ++i) {
    EXPECT_GT(a.rows[i].paper.factor, 1.0) << a.rows[i].f0_hz << " Hz";  // beyond the limit
    EXPECT_LT(a.rows[i].working.factor, 1.0) << a.rows[i].f0_hz << " Hz";
  }
  // The fixed-KL setting fails C8 (its error grows after a floor above 1 Hz).
  EXPECT_FALSE(a.paper_meets);
  EXPECT_EQ(claim_frequency(a).verdict,
            a.working_meets ? Verdict::kHoldsWithOtherSetting : Verdict::kDoesNotHold);
  EXPECT_EQ(claim_frequency(a).verdict, kExpectFrequency) << claim_frequency(a).measured;
  // The tuned setting amplifies a harmonic it cannot represent (N = 8 at 20 Hz).
  EXPECT_EQ(claim_frequency_harmonics(a).verdict, Verdict::kDoesNotHold)
      << claim_frequency_harmonics(a).measured;
}

// Section 4, Fig. 12: "in the presence of 1 Hz disturbance the proposed method outperforms the
// PD control" (emulated: 1 kHz, 0.1 um encoder, N = 100, fixed KL, full law).
TEST(PaperClaims, Fig12OutperformsPd) {
  const ExperimentAssessment a = assess_experiment(result("fig12"));
  ASSERT_EQ(a.rows.size(), 2u);
  for (const ExperimentRow& r : a.rows) {
    EXPECT_LT(r.paper.steady_rms_um, r.pd_steady_rms_um) << r.run;
    EXPECT_FALSE(r.paper.grows_after_floor) << r.run;
  }
  EXPECT_EQ(claim_experiment(a).verdict, Verdict::kHolds);
}

// Section 4, Fig. 13: "the learning performance with a fixed learning gain degrades with
// increasing disturbance frequency": one criterion, one row per assumed I/O delay.
TEST(PaperClaims, Fig13FixedGainDegradesWithFrequency) {
  const DegradeAssessment a = assess_degrade(result("fig13"));
  ASSERT_EQ(a.rows.size(), 6u);
  for (const DegradeRow& r : a.rows) {
    if (r.f0_hz == 1.0) {
      EXPECT_LT(r.paper.factor, 1.0) << r.run;
    } else {
      EXPECT_GT(r.paper.factor, 1.0) << r.run;
    }
  }
  EXPECT_EQ(claim_degrade(a, 0).verdict,
            a.degrades_no_delay ? Verdict::kHolds : Verdict::kDoesNotHold);
  EXPECT_EQ(claim_degrade(a, 0).verdict, kExpectDegradeNoDelay) << claim_degrade(a, 0).measured;
  EXPECT_EQ(claim_degrade(a, 1).verdict, kExpectDegradeDelay) << claim_degrade(a, 1).measured;
}

// Section 4: 200 Hz with N = 100 needs d = 0.1 ms >= 2 dt, i.e. at least 20 kHz: split.
TEST(PaperClaims, Sec4TwoHundredHertzSamplingRate) {
  const RateAssessment a = assess_rate(result("sec4"));
  EXPECT_NEAR(a.support_s, 1e-4, 1e-16);
  EXPECT_TRUE(a.implementable_20k);
  EXPECT_FALSE(a.implementable_10k);
  EXPECT_FALSE(a.implementable_11k);
  EXPECT_NE(a.refusal_10k.find("allow_undersampled_basis"), std::string::npos) << a.refusal_10k;
  EXPECT_EQ(claim_rate_implementable(a).verdict, Verdict::kHolds);
  // Not sufficient: no N = 100 setting of the grid converges at 20 kHz (10 settings).
  ASSERT_EQ(a.grid_20k.size(), 10u);
  for (const LearnerFacts& f : a.grid_20k) EXPECT_GT(f.factor, 1.0) << f.name;
  EXPECT_EQ(claim_rate_sufficient(a).verdict, Verdict::kDoesNotHold);
  // The remedy outside the paper learns at 10 kHz (and 20 kHz): below 1 % of PD at the end.
  EXPECT_LT(a.working_10k.factor, 1.0);
  EXPECT_LT(a.working_10k.last_ratio, 0.01);
  EXPECT_LT(a.working_20k.last_ratio, 0.01);
  EXPECT_EQ(claim_rate_remedy(a).verdict, Verdict::kHolds);
  // Table 1's own 11 kHz.
  ASSERT_TRUE(a.paper_11k.has_value());
  EXPECT_EQ(claim_rate_table1(a).verdict, kExpectTable1) << claim_rate_table1(a).measured;
  EXPECT_EQ(claim_fourier_basis().verdict, Verdict::kNotTested);
}

// Every verdict comes with its criterion.
TEST(PaperClaims, EveryRowStatesItsCriterion) {
  std::vector<ScenarioResult> all;
  for (const char* id : {"fig5", "fig6", "fig7", "fig8", "fig12", "fig13", "sec4"}) {
    all.push_back(result(id));
  }
  const std::vector<Claim> claims = evaluate_claims(all);
  EXPECT_EQ(claims.size(), 19u);
  for (const Claim& c : claims) {
    EXPECT_FALSE(c.criterion.empty()) << c.claim;
    EXPECT_FALSE(c.measured.empty()) << c.claim;
  }
}

// The phase margin at a crossing is the distance of the loop's phase to -180 deg + 360 k.
TEST(PaperMargins, PhaseDistanceToMinus180) {
  EXPECT_DOUBLE_EQ(phase_distance_to_minus_180_deg(-133.75), 46.25);
  EXPECT_DOUBLE_EQ(phase_distance_to_minus_180_deg(91.73), 88.27);  // -268.27: 88.27 away
  EXPECT_DOUBLE_EQ(phase_distance_to_minus_180_deg(170.0), 10.0);   // -190: 10 away
  EXPECT_DOUBLE_EQ(phase_distance_to_minus_180_deg(180.0), 0.0);
  EXPECT_DOUBLE_EQ(phase_distance_to_minus_180_deg(-180.0), 0.0);
  EXPECT_DOUBLE_EQ(phase_distance_to_minus_180_deg(0.0), 180.0);
}

// fig5's PD loop: the smallest margin over the five crossings is the first one's (46.25 deg);
// the crossing near 4716 Hz has phase +91.7 deg (-268.3), 88.3 deg away from -180, not -88.3.
TEST(PaperMargins, Fig5MarginIsTheSmallestDistanceOverTheCrossings) {
  const RunResult& r = result("fig5").runs.front();
  ASSERT_EQ(r.pd_crossing_margins.size(), 5u);
  for (const auto& x : r.pd_crossing_margins) {
    EXPECT_GE(x.margin_deg, 0.0) << x.frequency_hz;
    EXPECT_GE(x.margin_deg, r.pd_phase_margin_deg) << x.frequency_hz;
  }
  EXPECT_NEAR(r.pd_phase_margin_deg, 46.25, 0.2);                // SciPy (see Fig5PdCannotCope)
  EXPECT_NEAR(r.pd_phase_margin_hz, 758.5, 1.0);                 // at the first crossing
  EXPECT_NEAR(r.pd_crossing_margins[1].margin_deg, 88.27, 0.5);  // SciPy: 4716 Hz, +91.73 deg
}

// Fig. 12's 1 ms I/O delay: loop_plant() holds the sensor delay, counted once. SciPy (the same
// Pade(3) plant, ZOH at 1 kHz, times z^-1, C(z) = K (fs (1 - 1/z) + Lambda)): crossover
// 54.26 Hz with phase margin 33.08 deg, gain margin 6.58 dB at 109.0 Hz; counted twice it would
// be 13.55 deg and 2.35 dB at 69.6 Hz. Without the delay: 52.61 deg, 13.82 dB at 218.2 Hz.
// 0.2 deg / 0.05 dB / 1 Hz: the grid and root finding of stability_margins against SciPy's
// 400 001-point grid.
TEST(PaperMargins, Fig12IoDelayCountedOnce) {
  const ScenarioResult& s = result("fig12");
  const RunResult& d0 = *find_run(s, "io_delay_0");
  const RunResult& d1 = *find_run(s, "io_delay_1ms");
  ASSERT_TRUE(d0.pd_margins && d1.pd_margins);
  EXPECT_NEAR(d0.pd_phase_margin_deg, 52.61, 0.2);
  EXPECT_NEAR(d0.pd_margins->gain_margin_db, 13.82, 0.05);
  EXPECT_NEAR(d0.pd_margins->gm_freq_hz, 218.19, 1.0);
  EXPECT_NEAR(d1.pd_phase_margin_deg, 33.08, 0.2);
  EXPECT_NEAR(d1.pd_phase_margin_hz, 54.26, 1.0);
  EXPECT_NEAR(d1.pd_margins->gain_margin_db, 6.58, 0.05);
  EXPECT_NEAR(d1.pd_margins->gm_freq_hz, 109.01, 1.0);
}

// Figs. 2-4: the basis drawn from the kernel's regressor(): unit-area z sums to 1 at every t,
// and the N = 5 interpolant meets the influence function at the knots.
TEST(PaperClaims, Fig2to4BasisFromTheKernel) {
  const ScenarioResult& s = result("fig2to4");
  std::istringstream reg(s.basis_regressor_csv);
  std::string line;
  std::getline(reg, line);
  int rows = 0;
  while (std::getline(reg, line)) {
    std::istringstream cells(line);
    std::string cell;
    std::getline(cells, cell, ',');  // t
    double sum = 0;
    while (std::getline(cells, cell, ',')) sum += std::stod(cell);
    EXPECT_NEAR(sum, 1.0, 1e-12) << line;  // partition of unity, to rounding
    ++rows;
  }
  EXPECT_EQ(rows, 1001);
  std::istringstream ap(s.basis_approx_csv);
  std::getline(ap, line);
  for (int p = 0; std::getline(ap, line); ++p) {
    if (p % 200 != 0) continue;  // knots t = iT/5 of the 1001-point grid
    double t, f, g;
    char c1, c2;
    std::istringstream(line) >> t >> c1 >> f >> c2 >> g;
    EXPECT_NEAR(f, g, 1e-12) << line;
  }
}

// The multi-run layer: runs come last, each with a name and --set strings.
TEST(PaperScenarioFiles, RunsAreValidated) {
  const fs::path dir = fs::temp_directory_path() / ("smlc_test_runs_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const std::string base =
      "sample_rate_hz = 1000\n[controllers.pd]\nK = 2.417e-6\nLambda = 104.7\n";
  const PaperScenarioFile ok =
      read_paper_scenario(write("ok.toml", base + "[[runs]]\nname = \"a\"\nset = "
                                                  "[\"disturbance.f0_hz=5\"]\n"));
  ASSERT_EQ(ok.runs.size(), 1u);
  EXPECT_EQ(ok.runs[0].overrides, std::vector<std::string>{"disturbance.f0_hz=5"});
  EXPECT_EQ(ok.base_text, base);
  const auto message = [&](const std::string& text) {
    try {
      (void)read_paper_scenario(write("bad.toml", text));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message(base + "[[runs]]\nset = []\n").find("runs[1].name: required"),
            std::string::npos);
  EXPECT_NE(
      message(base + "[[runs]]\nname = \"a\"\n[[runs]]\nname = \"a\"\n").find("duplicate run name"),
      std::string::npos);
  EXPECT_NE(message(base + "[[runs]]\nname = \"a\"\nset = [1]\n").find("\"key=value\" string"),
            std::string::npos);
  EXPECT_NE(
      message(base + "[[runs]]\nname = \"a\"\n[plant]\ntype = \"vcm\"\n").find("must come last"),
      std::string::npos);
}

}  // namespace
