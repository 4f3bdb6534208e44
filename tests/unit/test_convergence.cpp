// The convergence analysis (include/smlc/analysis/convergence.hpp): the frequency-domain check,
// the exact periodic map (dense and iterative), the rational approximation, and validation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "smlc/analysis/convergence.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"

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

// At natural gain 830 (the example scenario at K_L = 40) the loop grows beyond 1e308 over the
// 5000-sample window, so M's entries are infinite. Eigen's solver on such a matrix returned
// whatever its workspace held: a sweep printed factors of 0, 1e57 and 1e88 for this point,
// changing with the heap. A factor of 0 would even have been read as "converges".
TEST(Convergence, AnOverflowingPeriodMapGivesNoFactorAndNoVerdict) {
  ConvergenceInputs in = inputs(25, 830.0);
  in.method = EigenMethod::kDense;
  const ConvergenceReport r = analyze_convergence(in);
  EXPECT_FALSE(r.exact.converged);
  EXPECT_TRUE(std::isnan(r.exact.factor_per_period)) << r.exact.factor_per_period;
  EXPECT_NE(r.exact.accuracy.find("overflows the double range"), std::string::npos)
      << r.exact.accuracy;
  EXPECT_EQ(r.verdict, Verdict::kUndetermined);
  // Below the overflow the same dense path still gives a finite, divergent factor.
  ConvergenceInputs high = inputs(25, 280.0);
  high.method = EigenMethod::kDense;
  const ConvergenceReport h = analyze_convergence(high);
  EXPECT_TRUE(h.exact.converged);
  EXPECT_EQ(h.verdict, Verdict::kDiverges);
  EXPECT_GT(h.exact.factor_per_period, 1e50);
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

namespace {

using namespace smlc;
using namespace smlc::analysis;

// The learning loop G (w~ -> s) is the kernel's own loop: with K_L = 0 an input disturbance d
// enters the simulator's closed loop where w~ does (u = w~ - K s, the plant driven by u + d), so
// the kernel's s is G applied to d. Both are linear recursions of the same system in other
// arithmetic orders: agreement to 1e-12 of max |s| is rounding.
TEST(ConvergenceLoop, LearningLoopIsTheKernelsLoopFromWToS) {
  for (const double gamma : {0.0, 3e5}) {
    ConvergenceInputs in = inputs(25, 0.0);
    in.smlc.Gamma = gamma;
    const StateSpace g = smlc_learning_loop(in.plant, in.smlc);
    EXPECT_EQ(g.nstates(), in.plant.nstates() + (gamma != 0 ? 2 : 1));
    sim::ClosedLoop<sim::LtiPlant<16>, SlidingModeLearningController<double, 1>> loop;
    ASSERT_TRUE(loop.plant.init(in.plant.A(), in.plant.B(), in.plant.C(), in.plant.D()));
    ASSERT_EQ(loop.controller.init(in.smlc, 1.0 / kFs), InitStatus::kOk);
    loop.configure(sim::SensorConfig{}, sim::ActuatorConfig{}, 1, 1.0 / kFs);
    Vector x = Vector::Zero(g.nstates());
    double worst = 0, peak = 0;
    for (int k = 0; k < 4000; ++k) {
      const double t = k / kFs;
      const double d = std::sin(2 * std::numbers::pi * 700 * t) +
                       0.3 * std::cos(2 * std::numbers::pi * 4321 * t);
      const double s_kernel = loop.tick(d, 0.0, 0.0).s;
      const double s_g = (g.C() * x)(0) + g.D()(0, 0) * d;
      x = g.A() * x + g.B().col(0) * d;
      worst = std::max(worst, std::abs(s_kernel - s_g));
      peak = std::max(peak, std::abs(s_kernel));
    }
    EXPECT_GT(peak, 0.0);
    EXPECT_LT(worst, 1e-12 * peak) << "Gamma = " << gamma;
  }
}

// K G is the map w~ -> K s of the frequency check (learning_loop_response), to rounding.
TEST(ConvergenceLoop, LearningLoopResponseIsKTimesG) {
  const ConvergenceInputs in = inputs(25, 1.0);
  Vector f(4);
  f << 1.0, 300.0, 974.0, 6000.0;
  const ComplexVector t = learning_loop_response(in, f);
  const ComplexVector gr = frequency_response(smlc_learning_loop(in.plant, in.smlc), f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    EXPECT_LT(std::abs(in.smlc.K * gr(i) - t(i)), 1e-10 * std::abs(t(i))) << f(i);
  }
}

struct StructuredCase {
  int n;
  double natural_gain;
  double sp_over_h;
  int lead;
  double leakage_per_s;
  double period_s;
};

// The structured (co-moving) method against the dense eigenvalues of M, on windows with one
// shape function per step (b = 1: 20 Hz, N = 200) and with several (60 Hz: P = 5000 samples
// over m = 3 periods, b = 3), with a kernel span, the phase lead and leakage. Tolerance 1e-8:
// Newton stops at steps of 1e-13 in log lambda_F, i.e. g x 1e-13 ~ 1e-11 in rho(M); the dense
// solver's rounding on a dominant eigenvalue of these non-normal maps is ~1e-12.
TEST(ConvergenceStructured, MatchesDense) {
  const std::vector<StructuredCase> cases = {
      {100, 1.0, 0.0, 0, 0.0, 1.0 / 60.0},  {25, 3.0, 1.5, 0, 0.0, 1.0 / 60.0},
      {100, 1.0, 0.0, 16, 0.0, 1.0 / 60.0}, {200, 1.0, 0.0, 0, 0.0, 1.0 / 20.0},
      {50, 1.0, 0.5, 3, 20.0, 1.0 / 40.0},
  };
  for (const StructuredCase& c : cases) {
    ConvergenceInputs in = inputs(c.n, c.natural_gain, c.period_s);
    in.smlc.sp_s = c.sp_over_h * c.period_s / c.n;
    in.smlc.lead_samples = c.lead;
    in.smlc.leakage_per_s = c.leakage_per_s;
    in.method = EigenMethod::kDense;
    const ExactCheck d = exact_check(in);
    in.method = EigenMethod::kStructured;
    const ExactCheck s = exact_check(in);
    ASSERT_TRUE(s.converged) << s.accuracy;
    EXPECT_NE(s.method.find("structured"), std::string::npos);
    EXPECT_FALSE(s.rational_approximation);
    EXPECT_NEAR(s.rho_window / d.rho_window, 1.0, 1e-8) << "N = " << c.n << ": " << s.accuracy;
    EXPECT_NEAR(s.dominant_eigenvalue.real(), d.dominant_eigenvalue.real(), 1e-8 * d.rho_window);
    EXPECT_NEAR(std::abs(s.dominant_eigenvalue.imag()), std::abs(d.dominant_eigenvalue.imag()),
                1e-8 * d.rho_window);
    EXPECT_NEAR(s.feedback_factor_per_period / d.feedback_factor_per_period, 1.0, 1e-9);
  }
}

// A window without shift symmetry (10 Hz: P = 10000 samples, N = 1999 prime: gcd 1) and a state
// too large for the dense method: analysed at the nearby period with 5 samples per shape
// function, and the report says so.
TEST(ConvergenceStructured, NoSymmetryUsesANearbyPeriodAndSaysSo) {
  ConvergenceInputs in = inputs(1999, 1.0, 0.1);
  const ConvergenceReport r = analyze_convergence(in);
  EXPECT_TRUE(r.exact.converged) << r.exact.accuracy;
  EXPECT_TRUE(r.exact.rational_approximation);
  EXPECT_EQ(r.exact.window_samples, 1999 * 5);
  EXPECT_NEAR(r.exact.period_used_s, 0.09995, 1e-15);
  EXPECT_NE(r.exact.accuracy.find("nearby T'"), std::string::npos) << r.exact.accuracy;
  EXPECT_NE(r.verdict, Verdict::kUndetermined);
}

// An eigensolver that did not converge gives no verdict, never "converges".
TEST(ConvergenceStructured, UnconvergedEigensolverGivesNoVerdict) {
  ConvergenceInputs in = inputs(100, 1.0);
  in.method = EigenMethod::kIterative;
  in.iterative_max_restarts = 1;
  const ConvergenceReport r = analyze_convergence(in);
  EXPECT_FALSE(r.exact.converged);
  EXPECT_EQ(r.verdict, Verdict::kUndetermined);
  EXPECT_TRUE(std::isnan(r.exact.factor_per_period));
  const std::string text = format_report(r);
  EXPECT_EQ(text.rfind("verdict: NONE", 0), 0u) << text;
  EXPECT_EQ(text.find("CONVERGES"), std::string::npos) << text;
  EXPECT_STREQ(to_string(r.verdict), "undetermined");
}

// Progress lines reach the callback on a long analysis.
TEST(ConvergenceStructured, ReportsProgress) {
  ConvergenceInputs in = inputs(1000, 1.0, 1.0);
  std::vector<std::string> lines;
  in.progress = [&](const std::string& l) { lines.push_back(l); };
  const ExactCheck e = exact_check(in);
  EXPECT_TRUE(e.converged) << e.accuracy;
  EXPECT_FALSE(lines.empty());
}

}  // namespace

namespace {

using namespace smlc;
using namespace smlc::analysis;

// The paper's loop from its parts: C(z) = K (fs (1 - z^-1) + Lambda) in negative feedback, w~ at
// the plant input, s = C e / K. Same G as smlc_learning_loop (same frequency response to
// rounding), and the same exact factor through ConvergenceInputs::learning_loop.
TEST(ConvergenceLoop, ComposedPaperLoopIsSmlcLearningLoop) {
  const ConvergenceInputs paper = inputs(25, 1.0);
  const double fs = kFs;
  Matrix ca(1, 1), cb(1, 1), cc(1, 1), cd(1, 1);
  ca << 0.0;
  cb << 1.0;
  cc << -kK * fs;
  cd << kK * (fs + kLambda);
  LoopParts parts;
  parts.plant = paper.plant;
  parts.feedback = StateSpace(ca, cb, cc, cd, 1.0 / fs);
  parts.signal_gain = 1.0 / kK;
  int fb = -1;
  const StateSpace g = compose_learning_loop(parts, &fb);
  EXPECT_EQ(fb, paper.plant.nstates() + 1);
  Vector f(4);
  f << 1.0, 300.0, 974.0, 6000.0;
  const ComplexVector a = frequency_response(g, f);
  const ComplexVector b = frequency_response(smlc_learning_loop(paper.plant, paper.smlc), f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    EXPECT_LT(std::abs(a(i) - b(i)), 1e-10 * std::abs(b(i))) << f(i);
  }
  ConvergenceInputs in = paper;
  in.learning_loop = g;
  in.feedback_states = fb;
  const ExactCheck e1 = exact_check(paper);
  const ExactCheck e2 = exact_check(in);
  // The same system in another realisation: the dense eigenvalues agree to rounding (1e-9 on
  // this non-normal map).
  EXPECT_NEAR(e2.factor_per_period / e1.factor_per_period, 1.0, 1e-9);
  EXPECT_NEAR(e2.feedback_factor_per_period / e1.feedback_factor_per_period, 1.0, 1e-6);
  // Bad parts are named.
  LoopParts bad = parts;
  bad.feedback = StateSpace(ca, cb, cc, cd, 0.5 / fs);
  EXPECT_THROW((void)compose_learning_loop(bad), std::invalid_argument);
  ConvergenceInputs wrong = in;
  wrong.feedback_states = 99;
  EXPECT_THROW((void)exact_check(wrong), std::invalid_argument);
}

}  // namespace
