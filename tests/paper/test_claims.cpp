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
  EXPECT_GT(a.pd_steady_rms_um, 100 * a.best_smlc_steady_rms_um);
  // The gains' design point (scenario comment): first 0 dB crossing near 755 Hz with ~46 deg,
  // five crossings in all. 5 % / 3 deg: the Pade(3) model and the grid refinement.
  EXPECT_NEAR(a.pd_crossover_hz, 755.0, 0.05 * 755.0);
  EXPECT_NEAR(a.pd_phase_margin_deg, 46.0, 3.0);
  EXPECT_EQ(a.pd_crossings, 5);
  EXPECT_EQ(claim_pd_cannot_cope(a).verdict, Verdict::kHolds);
}

// Section 3, Fig. 5: "the repetitive tracking error ... is eliminated after five learning
// periods". N = 100 (the paper's value) is predicted and shown to diverge at 60 Hz / 100 kHz.
TEST(PaperClaims, Fig5FiveLearningPeriods) {
  const FivePeriodsAssessment a = assess_five_periods(result("fig5"));
  EXPECT_LT(a.working_ratio_at_5, 0.01);  // the criterion: < 1 % of PD by period 5
  ASSERT_TRUE(a.working.periods_to_1pct.has_value());
  EXPECT_LE(*a.working.periods_to_1pct, 5);
  EXPECT_LT(a.working.factor, 1.0);
  // The paper's setting: predicted to diverge, and the simulation shows it: the error grows
  // more than tenfold from its minimum by the end of the 60 periods.
  EXPECT_GT(a.paper.factor, 1.0);
  EXPECT_GT(a.paper.basis_content_hz, a.paper.phase_limit_hz);
  EXPECT_GT(a.paper.last_ratio, 10 * a.paper.min_ratio);
  EXPECT_GE(a.paper.min_period, 5);  // it first looks converged
  // The phase-lead remedy converges.
  ASSERT_TRUE(a.lead.has_value());
  EXPECT_LT(a.lead->factor, 1.0);
  ASSERT_TRUE(a.lead->periods_to_1pct.has_value());
  EXPECT_LE(*a.lead->periods_to_1pct, 10);
  EXPECT_EQ(claim_five_periods(a).verdict, Verdict::kHoldsWithOtherSetting);
}

// Section 3, Fig. 6: "error component due to fundamental frequency 60 Hz has been removed".
TEST(PaperClaims, Fig6SixtyHertzRemoved) {
  const SpectrumAssessment a = assess_spectrum(result("fig6"));
  EXPECT_LE(a.working_60hz_db, -40.0);  // the criterion: 40 dB below PD's
  EXPECT_LE(a.working_worst_harmonic_db, -40.0);
  // The paper's N = 100 is diverging: its total error exceeds PD's by the end of the run.
  EXPECT_GT(a.paper_steady_over_pd, 1.0);
  EXPECT_EQ(claim_spectrum(a).verdict, Verdict::kHoldsWithOtherSetting);
}

// Section 3, Fig. 7: "robust in the presence of white noise and the repetitive error
// convergence capability is not degraded".
TEST(PaperClaims, Fig7NoiseDoesNotDegradeConvergence) {
  const NoiseAssessment a = assess_noise(result("fig7"));
  EXPECT_EQ(a.input_noise_std_a, 0.005);
  EXPECT_EQ(a.measurement_noise_std_um, 2.0);
  // Q = 0: linear loop, superposition to rounding (two runs of 1e5 samples; 1e-9 leaves a
  // wide margin over the ~1e-13 seen).
  EXPECT_LT(a.superposition_error, 1e-9);
  ASSERT_TRUE(a.periods_to_1pct_noise && a.periods_to_1pct_clean);
  EXPECT_EQ(*a.periods_to_1pct_noise, *a.periods_to_1pct_clean);
  // The price: learning amplifies the non-repeatable error, by less than half.
  EXPECT_GT(a.nrpe_3sigma_smlc_um, a.nrpe_3sigma_pd_um);
  EXPECT_LT(a.nrpe_3sigma_smlc_um, 1.5 * a.nrpe_3sigma_pd_um);
  EXPECT_EQ(claim_noise(a).verdict, Verdict::kHolds);
}

// Section 3, Fig. 8: "the lower the disturbance frequency is, the faster the tracking error
// converges" (1 kHz).
TEST(PaperClaims, Fig8LowerFrequencyConvergesFaster) {
  const FrequencyAssessment a = assess_frequency(result("fig8"));
  ASSERT_GE(a.rows.size(), 5u);
  EXPECT_TRUE(a.paper_monotone);
  EXPECT_LT(a.rows.front().paper.factor, 1.0);  // 1 Hz converges with the fixed KL
  for (std::size_t i = 1; i < a.rows.size(); ++i) {
    EXPECT_GT(a.rows[i].paper.factor, 1.0) << a.rows[i].f0_hz << " Hz";  // beyond the limit
  }
  EXPECT_TRUE(a.working_all_converge);
  EXPECT_EQ(claim_frequency(a).verdict, Verdict::kHolds);
}

// Section 4, Figs. 12-13: "the learning performance with a fixed learning gain degrades with
// increasing disturbance frequency" (emulated: 1 kHz, 0.1 um encoder, N = 100).
TEST(PaperClaims, Fig13FixedGainDegradesWithFrequency) {
  const DegradeAssessment a = assess_degrade(result("fig13"));
  EXPECT_TRUE(a.degrades_no_delay);
  EXPECT_TRUE(a.lowest_best_with_delay);
  for (const DegradeRow& r : a.rows) {
    if (r.f0_hz == 1.0) {
      EXPECT_LT(r.paper.factor, 1.0) << r.run;
      EXPECT_LT(r.paper.last_ratio, 0.01) << r.run;  // below 1 % of PD after 30 periods
    } else {
      EXPECT_GT(r.paper.factor, 1.0) << r.run;
    }
  }
  EXPECT_EQ(claim_degrade(a).verdict, Verdict::kHolds);
}

// Section 4: 200 Hz with N = 100 needs d = 0.1 ms >= 2 dt, i.e. at least 20 kHz.
TEST(PaperClaims, Sec4TwoHundredHertzSamplingRate) {
  const RateAssessment a = assess_rate(result("sec4"));
  EXPECT_NEAR(a.support_s, 1e-4, 1e-16);
  EXPECT_TRUE(a.implementable_20k);
  EXPECT_FALSE(a.implementable_10k);
  EXPECT_NE(a.refusal_10k.find("allow_undersampled_basis"), std::string::npos) << a.refusal_10k;
  // Learning with N = 100 is predicted to diverge at both rates (sp = 2h; DESIGN.md section 5).
  EXPECT_GT(a.paper_20k.factor, 1.0);
  EXPECT_GT(a.paper_10k.factor, 1.0);
  // N = 10 with a 0.3 ms lead learns at both: below 1 % of PD at the end.
  EXPECT_LT(a.working_20k.factor, 1.0);
  EXPECT_LT(a.working_10k.factor, 1.0);
  EXPECT_LT(a.working_20k.last_ratio, 0.01);
  EXPECT_LT(a.working_10k.last_ratio, 0.01);
  EXPECT_EQ(claim_rate(a).verdict, Verdict::kDoesNotHold);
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
