// The SMLC on the Fourier basis (basis = "fourier", the paper's Section 4 alternative; issue 14):
// the regressor against a quadrature of the kernel integral, table and closed form bit for bit,
// the predicted convergence factor against the simulated decay on two loops, the learned state
// saved, restored and continued bit for bit, validation that names H, and the scenario keys.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "smlc/analysis/convergence.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/io/learned_state.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/scenario/scenario.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using namespace smlc;

constexpr double kFs = 100e3;
constexpr double kLambda = 2.0 * std::numbers::pi * 700.0 / 3.0;
const double kK = 2.0 * std::numbers::pi * 700.0 / (1.3e8 * std::sqrt(1.0 + 1.0 / 9.0));

SmlcConfig fourier(int harmonics, double period_s, double g) {
  SmlcConfig c;
  c.K = kK;
  c.Lambda = kLambda;
  c.basis = BasisKind::kFourier;
  c.N = 2 * harmonics + 1;
  c.period_s = period_s;
  // Each coefficient sees sum over a period of z^2 = T/(2 dt) samples of its cos^2: K_L = g K/T
  // changes a harmonic in phase with the loop by about g/2 of itself per period.
  c.KL = g * kK / period_s;
  return c;
}

// z_i(t) = integral Ker(t, tau) Phi_i(tau) dtau by the composite trapezoid rule over the kernel's
// support, 20000 intervals (an independent evaluation of Eq. 12 for the Fourier Phi_i: the
// closed form is G_h Phi_i).
double z_by_quadrature(double fraction, int index, double sp_over_t) {
  const double a = 0.5 * sp_over_t;  // half-width, in periods
  const int n = 20000;
  double sum = 0;
  for (int k = 0; k <= n; ++k) {
    const double v = -a + 2 * a * k / n;
    const double ker = (a - std::abs(v)) / (a * a);
    const double x = fraction + v;
    const int h = (index + 1) / 2;
    const double phi = index == 0    ? 1.0
                       : (index & 1) ? std::cos(2 * std::numbers::pi * h * x)
                                     : std::sin(2 * std::numbers::pi * h * x);
    sum += (k == 0 || k == n ? 0.5 : 1.0) * ker * phi;
  }
  return sum * 2 * a / n;
}

TEST(FourierBasis, RegressorIsTheKernelIntegralOfTheHarmonics) {
  SmlcConfig c = fourier(6, 1.0 / 60.0, 0.5);
  c.sp_s = 0.3 * c.period_s;
  SlidingModeLearningController<double> k;
  ASSERT_EQ(k.init(c, 1.0 / kFs), InitStatus::kOk);
  std::vector<int> idx(13);
  std::vector<double> z(13);
  for (double f : {0.0, 0.137, 0.5, 0.91}) {
    ASSERT_EQ(k.regressor(f, idx, z), 13);
    for (int i = 0; i < 13; ++i) {
      EXPECT_EQ(idx[i], i);
      // Trapezoid error on a kink-free-inside integrand of 20000 intervals: < 1e-8.
      EXPECT_NEAR(z[i], z_by_quadrature(f, i, 0.3), 1e-8) << "f " << f << " i " << i;
    }
  }
  // The Dirac kernel: z_i = Phi_i exactly (G_h = 1).
  c.sp_s = 0;
  ASSERT_EQ(k.init(c, 1.0 / kFs), InitStatus::kOk);
  ASSERT_EQ(k.regressor(0.125, idx, z), 13);
  EXPECT_EQ(z[0], 1.0);
  EXPECT_NEAR(z[1], std::cos(2 * std::numbers::pi * 0.125), 1e-15);  // rounding of cos
  EXPECT_NEAR(z[4], std::sin(4 * std::numbers::pi * 0.125), 1e-15);
}

std::vector<double> drive(SlidingModeLearningController<double>& c, int from, int to) {
  std::vector<double> u;
  for (int k = from; k < to; ++k) {
    const double e =
        0.2 * std::sin(2 * std::numbers::pi * 60 * k / kFs) + 0.01 * std::cos(0.37 * k);
    u.push_back(c.step(e).u);
  }
  return u;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(FourierBasis, TableAndClosedFormGiveTheSameBits) {
  for (int lead : {0, 7}) {
    SmlcConfig c = fourier(4, 1.0 / 60.0, 0.5);
    c.lead_samples = lead;
    c.sp_s = 0.1 * c.period_s;
    SlidingModeLearningController<double> table, closed;
    ASSERT_EQ(table.init(c, 1.0 / kFs), InitStatus::kOk);
    c.max_table_entries = 0;
    ASSERT_EQ(closed.init(c, 1.0 / kFs), InitStatus::kOk);
    ASSERT_TRUE(table.uses_table());
    ASSERT_FALSE(closed.uses_table());
    EXPECT_TRUE(same_bits(drive(table, 0, 6000), drive(closed, 0, 6000))) << "lead " << lead;
  }
}

TEST(FourierBasis, SavedRestoredAndContinuedGivesTheBitsOfAnUninterruptedRun) {
  SmlcConfig c = fourier(5, 1.0 / 60.0, 0.5);
  c.Gamma = 1e4;
  c.Q = 1e-6;
  SlidingModeLearningController<double> run, first, second;
  ASSERT_EQ(run.init(c, 1.0 / kFs), InitStatus::kOk);
  ASSERT_EQ(first.init(c, 1.0 / kFs), InitStatus::kOk);
  ASSERT_EQ(second.init(c, 1.0 / kFs), InitStatus::kOk);
  std::vector<double> whole = drive(run, 0, 7000);
  std::vector<double> part = drive(first, 0, 3333);
  const std::string text =
      io::serialize_learned_state(io::capture_learned_state(first, "vcm test"));
  EXPECT_NE(text.find("basis fourier"), std::string::npos);
  const io::LearnedState saved = io::parse_learned_state(text, "mem");
  EXPECT_EQ(io::check_compatible(saved, io::capture_learned_state(second, "vcm test"), "mem"), "");
  EXPECT_EQ(io::apply_learned_state(saved, second), "");
  const std::vector<double> rest = drive(second, 3333, 7000);
  part.insert(part.end(), rest.begin(), rest.end());
  EXPECT_TRUE(same_bits(whole, part));
  // A hat controller of the same size refuses the file, naming the basis.
  SmlcConfig hat = c;
  hat.basis = BasisKind::kHat;
  SlidingModeLearningController<double> other;
  ASSERT_EQ(other.init(hat, 1.0 / kFs), InitStatus::kOk);
  try {
    (void)io::check_compatible(saved, io::capture_learned_state(other, "vcm test"), "mem");
    ADD_FAILURE() << "a hat controller accepted a Fourier state";
  } catch (const io::LearnedStateError& e) {
    EXPECT_NE(std::string(e.what()).find("basis: file fourier, controller hat"), std::string::npos)
        << e.what();
  }
}

// Predicted (the exact Floquet analysis on the kernel's own regressor, dense) against the
// simulated decay, on the paper's VCM at 100 kHz and at 20 kHz.
TEST(FourierBasis, PredictedFactorMatchesSimulatedDecayOnTwoLoops) {
  struct Case {
    double fs, g;
    int harmonics, periods, windows;
  };
  for (const Case& cs : {Case{100e3, 0.6, 4, 60, 6}, Case{20e3, 0.3, 3, 80, 6}}) {
    const double period = 1.0 / 60.0;
    SmlcConfig c = fourier(cs.harmonics, period, cs.g);
    analysis::ConvergenceInputs in;
    in.plant = vcm_discrete(cs.fs);
    in.sample_rate_hz = cs.fs;
    in.smlc = c;
    const analysis::ConvergenceReport r = analysis::analyze_convergence(in);
    ASSERT_EQ(r.verdict, analysis::Verdict::kConverges);
    EXPECT_EQ(r.exact.method, "dense");
    sim::SimulationSpec spec;
    spec.plant.discrete = in.plant;
    spec.sample_rate_hz = cs.fs;
    spec.ticks = static_cast<std::int64_t>(std::ceil(cs.periods * cs.fs * period));
    spec.input_disturbance.sinusoids.push_back(
        {.f0_hz = 60.0,
         .bias = 0.0,
         .harmonics = {{.order = 1, .amplitude = 0.01, .phase_rad = 0},
                       {.order = 2, .amplitude = 0.004, .phase_rad = 1},
                       {.order = 5, .amplitude = 0.002, .phase_rad = 2}}});
    sim::ControllerSpec sm;
    sm.name = "smlc";
    sm.kind = sim::ControllerKind::kSmlc;
    sm.smlc = c;
    spec.controllers = {sm};
    const sim::SimulationResult res = sim::simulate(spec);
    const double meas = analysis::simulated_factor_per_period(
        res.controllers[0].trace.e_um, r.exact.window_samples, r.exact.window_periods, cs.windows);
    std::printf("fs %g H %d g %g: predicted %.5f simulated %.5f\n", cs.fs, cs.harmonics, cs.g,
                r.exact.factor_per_period, meas);
    // The measured ratio still carries the subdominant modes' decaying share (several within a
    // few percent of the dominant one): 2 % over 6 windows.
    EXPECT_NEAR(meas / r.exact.factor_per_period, 1.0, 0.02) << "fs " << cs.fs;
  }
}

TEST(FourierBasis, ValidationNamesH) {
  SmlcConfig c = fourier(900, 1.0 / 60.0, 0.5);  // 900/T = 54 kHz > Nyquist at 100 kHz
  std::string all;
  for (const Problem& p : find_problems(c, 1.0 / kFs, "controllers.smlc"))
    all += p.to_string() + "\n";
  EXPECT_NE(all.find("controllers.smlc.H = 900"), std::string::npos) << all;
  EXPECT_NE(all.find("Nyquist"), std::string::npos) << all;
  c = fourier(3, 1.0 / 60.0, 0.5);
  c.leakage_per_s = 1.0;
  all.clear();
  for (const Problem& p : find_problems(c, 1.0 / kFs, "controllers.smlc"))
    all += p.to_string() + "\n";
  EXPECT_NE(all.find("controllers.smlc.leakage_per_s"), std::string::npos) << all;
  EXPECT_EQ(SlidingModeLearningController<double>().init(c, 1.0 / kFs), InitStatus::kBadOption);
  c = fourier(kMaxFourierHarmonics + 1, 100.0, 0.5);
  all.clear();
  for (const Problem& p : find_problems(c, 1.0 / kFs, "c")) all += p.to_string() + "\n";
  EXPECT_NE(all.find("c.H = 1025"), std::string::npos) << all;
}

const std::string kScenario = R"(name = "f"
sample_rate_hz = 100000.0
duration_periods = 3
[controllers.pd]
K = 3.383e-5
Lambda = 1466.0
[controllers.smlc_fourier]
K = 3.383e-5
Lambda = 1466.0
KL = 0.001
basis = "fourier"
H = 4
)";

TEST(FourierBasis, ScenarioKeysAreReadValidatedAndRecorded) {
  const scenario::LoadResult r = scenario::load_scenario_text(kScenario, "f.toml", SMLC_SOURCE_DIR);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const SmlcConfig& c = r.scenario->controllers[1].smlc;
  EXPECT_EQ(c.basis, BasisKind::kFourier);
  EXPECT_EQ(c.N, 9);
  const std::string json = scenario::to_json(*r.scenario);
  EXPECT_NE(json.find("\"basis\": \"fourier\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"H\": 4"), std::string::npos) << json;
  // The resolved configuration reruns as a scenario.
  const scenario::LoadResult again =
      scenario::load_scenario_text(json, "f.json", SMLC_SOURCE_DIR, {}, true);
  ASSERT_TRUE(again.ok()) << again.problems_text();
  EXPECT_EQ(scenario::to_json(*again.scenario), json);
  // N with the Fourier basis, and a missing H, are named.
  std::string bad = kScenario;
  bad.replace(bad.find("H = 4"), 5, "N = 9");
  const scenario::LoadResult b = scenario::load_scenario_text(bad, "f.toml", SMLC_SOURCE_DIR);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.problems_text().find("controllers.smlc_fourier.N"), std::string::npos)
      << b.problems_text();
  EXPECT_NE(b.problems_text().find("controllers.smlc_fourier.H"), std::string::npos)
      << b.problems_text();
}

}  // namespace
