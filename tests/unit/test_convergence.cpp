// The convergence analysis (include/smlc/analysis/convergence.hpp): the frequency-domain check,
// the exact periodic map (dense and iterative), the rational approximation, and validation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "smlc/analysis/convergence.hpp"
#include "smlc/plant/vcm.hpp"

namespace {

using namespace smlc;
using namespace smlc::analysis;

constexpr double kFs = 100e3;
constexpr double kLambda = 2.0 * std::numbers::pi * 700.0 / 3.0;
const double kK = 2.0 * std::numbers::pi * 700.0 / (1.3e8 * std::sqrt(1.0 + 1.0 / 9.0));

ConvergenceInputs inputs(int n, double natural_gain, double period_s = 1.0 / 60.0) {
  static const StateSpace plant = vcm_discrete(kFs);
  ConvergenceInputs in;
  in.plant = plant;
  in.sample_rate_hz = kFs;
  in.smlc.K = kK;
  in.smlc.Lambda = kLambda;
  in.smlc.N = n;
  in.smlc.period_s = period_s;
  in.smlc.KL = natural_gain * kK / (period_s / n);
  return in;
}

TEST(Convergence, LearningLoopResponseIsOneAtLowFrequencyAndMatchesItsFormula) {
  const ConvergenceInputs in = inputs(25, 1.0);
  Vector f(2);
  f << 1.0, 1500.0;
  const ComplexVector t = learning_loop_response(in, f);
  // |L| ~ K k Lambda / w^2 ~ 2.4e5 at 1 Hz: T = L/(1+L) within 1e-5 of 1.
  EXPECT_NEAR(t(0).real(), 1.0, 1e-5);
  EXPECT_NEAR(t(0).imag(), 0.0, 1e-3);
  // The lead multiplies by e^{j w lead dt}.
  ConvergenceInputs lead = in;
  lead.smlc.lead_samples = 10;
  const ComplexVector tl = learning_loop_response(lead, f);
  const std::complex<double> rot = std::polar(1.0, 2.0 * std::numbers::pi * 1500.0 * 10 / kFs);
  EXPECT_LT(std::abs(tl(1) - t(1) * rot), 1e-12 * std::abs(t(1)));
}

TEST(Convergence, PhaseLimitAndHarmonicsBeyondIt) {
  const FrequencyCheck f = frequency_check(inputs(100, 1.0));
  // DESIGN.md section 3: near 900 Hz for a 100 kHz loop with a ~700 Hz crossover, Td = 88 us.
  EXPECT_GT(f.phase_limit_hz, 850.0);
  EXPECT_LT(f.phase_limit_hz, 1100.0);
  Vector at(2);
  at << f.phase_limit_hz * (1 - 1e-6), f.phase_limit_hz * (1 + 1e-6);
  const ComplexVector t = learning_loop_response(inputs(100, 1.0), at);
  EXPECT_GT(t(0).real(), 0.0);  // the limit is where Re T changes sign
  EXPECT_LT(t(1).real(), 0.0);
  EXPECT_DOUBLE_EQ(f.basis_content_hz, 3000.0);
  EXPECT_TRUE(f.basis_beyond_limit);
  EXPECT_EQ(f.harmonics_within + static_cast<int>(f.harmonics_beyond_hz.size()), 50);
  ASSERT_FALSE(f.harmonics_beyond_hz.empty());
  EXPECT_GE(f.harmonics_beyond_hz.front(), f.phase_limit_hz);
  EXPECT_LT(f.harmonics_beyond_hz.front() - 60.0, f.phase_limit_hz);
  EXPECT_FALSE(frequency_check(inputs(25, 1.0)).basis_beyond_limit);  // 750 Hz
}

TEST(Convergence, ExactCheckStateAndWindow) {
  ConvergenceInputs in = inputs(25, 1.0);
  const ExactCheck e = exact_check(in);
  EXPECT_EQ(e.window_samples, 5000);  // fs T = 5000/3
  EXPECT_EQ(e.window_periods, 3);
  EXPECT_FALSE(e.rational_approximation);
  EXPECT_EQ(e.dimension, 9 + 1 + 25);  // plant, e[k-1], coefficients; no integral (Gamma = 0)
  EXPECT_NEAR(e.factor_per_period, std::pow(e.rho_window, 1.0 / 3.0), 1e-15);
  EXPECT_LT(e.feedback_factor_per_period, 1e-3);  // the PD loop alone is well damped
  in.smlc.Gamma = 1e5;
  EXPECT_EQ(exact_check(in).dimension, 9 + 2 + 25);  // the integral feeds back now
}

TEST(Convergence, DenseAndIterativeAgree) {
  ConvergenceInputs in = inputs(100, 1.0);
  in.method = EigenMethod::kDense;
  const ExactCheck d = exact_check(in);
  in.method = EigenMethod::kIterative;
  const ExactCheck it = exact_check(in);
  EXPECT_TRUE(it.converged);
  // Arnoldi with tolerance 1e-12 on a well-separated dominant eigenvalue: 1e-9 relative.
  EXPECT_NEAR(it.rho_window / d.rho_window, 1.0, 1e-9);
  EXPECT_EQ(d.method, "dense");
  EXPECT_NE(it.method.find("iterative"), std::string::npos);
}

TEST(Convergence, IrrationalPeriodUsesARationalApproximationAndSaysSo) {
  ConvergenceInputs in = inputs(20, 1.0, 1.0 / 61.2345678);
  in.max_denominator = 7;
  const ConvergenceReport r = analyze_convergence(in);
  EXPECT_TRUE(r.exact.rational_approximation);
  EXPECT_LE(r.exact.window_periods, 7);
  EXPECT_NEAR(r.exact.period_used_s * 61.2345678, 1.0, 1e-3);
  bool said = false;
  for (const auto& n : r.notes) said = said || n.find("analysed at T'") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(Convergence, VerdictsAndHints) {
  const ConvergenceReport bad = analyze_convergence(inputs(100, 1.0));
  EXPECT_EQ(bad.verdict, Verdict::kDiverges);
  bool reduce = false, lead = false;
  for (const auto& h : bad.hints) {
    reduce = reduce || h.find("reduce N") != std::string::npos;
    lead = lead || h.find("lead_samples") != std::string::npos;
  }
  EXPECT_TRUE(reduce);
  EXPECT_TRUE(lead);
  const std::string text = format_report(bad);
  EXPECT_EQ(text.rfind("verdict: DIVERGES", 0), 0u) << text;
  const ConvergenceReport good = analyze_convergence(inputs(25, 1.0));
  EXPECT_EQ(good.verdict, Verdict::kConverges);
  EXPECT_DOUBLE_EQ(good.natural_gain, 1.0);
  // Too much gain: divergent above about 5 (DESIGN.md section 3).
  EXPECT_EQ(analyze_convergence(inputs(25, 8.0)).verdict, Verdict::kDiverges);
}

TEST(Convergence, ValidationNamesTheProblem) {
  ConvergenceInputs in = inputs(1, 1.0);
  in.sample_rate_hz = 50e3;  // plant discretised at 100 kHz
  try {
    (void)analyze_convergence(in);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("plant.dt = 1e-05 s: must equal 1/sample_rate_hz"), std::string::npos) << m;
    EXPECT_NE(m.find("smlc.N"), std::string::npos) << m;
  }
}

}  // namespace
