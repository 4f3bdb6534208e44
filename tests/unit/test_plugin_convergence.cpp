// The learning plug-in's convergence analysis (issue 12 item 5, docs/convergence.md "Any
// loop"): scenario::convergence_inputs lifts the whole linear loop (baseline chain, filters at
// their rates, the plant at Ts / substeps with its delays, the injection point, the learning
// signal) to Ts, and the period-to-period factor of that loop is checked against the decay
// simulated by the harness on three loops, one of them a PID + notches + multirate loop.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "smlc/analysis/convergence.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace sc = smlc::scenario;
namespace an = smlc::analysis;
namespace {

sc::Scenario load(const std::string& text) {
  const sc::LoadResult r = sc::load_scenario_text(text, "t.toml", SMLC_SOURCE_DIR);
  EXPECT_TRUE(r.ok()) << r.problems_text();
  if (!r.ok()) throw std::runtime_error("scenario refused");
  return *r.scenario;
}

const sc::ControllerConfig& controller(const sc::Scenario& s, const std::string& name) {
  for (const auto& c : s.controllers) {
    if (c.name == name) return c;
  }
  throw std::logic_error(name);
}

an::ConvergenceReport predict(const sc::Scenario& s, const std::string& name) {
  return an::analyze_convergence(sc::convergence_inputs(s, controller(s, name)));
}

// The factor per period measured from the simulated true error of controller `name` (run from
// rest under the scenario's periodic disturbance, no noise), over the last `windows` repeat
// windows above the rounding floor (analysis::simulated_factor_per_period).
double simulated(const sc::Scenario& s, const std::string& name, const an::ConvergenceReport& r,
                 int windows) {
  sc::RunOptions o;
  o.analyze = false;
  o.psd = false;
  const sc::RunOutput out = sc::run_scenario(s, o);
  for (const auto& c : out.sim.controllers) {
    if (c.name != name) continue;
    EXPECT_EQ(c.status, smlc::sim::RunStatus::kOk) << name;
    return an::simulated_factor_per_period(c.trace.e_um, r.exact.window_samples,
                                           r.exact.window_periods, windows);
  }
  throw std::logic_error(name);
}

const std::string kPid = R"(
[controllers.pid]
type = "lti"
design = "pid"
kp = 0.0496
ki = 15.0
kd = 3.383e-5
tf_s = 8e-6
)";

void expect_prediction_matches(const std::string& label, const sc::Scenario& s,
                               const std::string& name, int windows, double rel_tol) {
  const an::ConvergenceReport r = predict(s, name);
  ASSERT_TRUE(r.exact.converged) << label << ": " << r.exact.accuracy;
  const double meas = simulated(s, name, r, windows);
  std::printf("%s: predicted %.6f, simulated %.6f per period (feedback alone %.3g)\n",
              label.c_str(), r.exact.factor_per_period, meas, r.exact.feedback_factor_per_period);
  ::testing::Test::RecordProperty(label, "predicted " + std::to_string(r.exact.factor_per_period) +
                                             " simulated " + std::to_string(meas));
  ASSERT_TRUE(std::isfinite(meas)) << label << ": too few windows above the rounding floor";
  EXPECT_NEAR(meas / r.exact.factor_per_period, 1.0, rel_tol) << label;
  EXPECT_LT(r.exact.feedback_factor_per_period, 1.0) << label;
}

// Loop 1: the paper's PD written as an lti block with a plug-in learning from the paper's
// surface at the plant input is the paper's SMLC: the same factor as the built-in SMLC's own
// analysis (two constructions of G: smlc_learning_loop and the lifted loop), and the simulated
// decay. Tolerance of the two predictions: the structured method certifies rho to 1e-6
// relative (ExactCheck::accuracy); the simulated ratio still carries the share of subdominant
// eigenvalues within a few percent of the dominant one (tests/paper: 1 % for this setting).
TEST(PluginConvergence, ThePapersLoopAsAPluginHasThePapersFactor) {
  const sc::Scenario s = load(R"(name = "t"
sample_rate_hz = 100000.0
duration_periods = 90
[record]
signals = ["e"]
[controllers.lti_pd]
type = "lti"
design = "tf"
num = [3.43259478, -3.383]
den = [1.0, 0.0]
dt_s = 1e-5
[controllers.smlc]
K = 3.383e-5
Lambda = 1466.0
KL = 0.050745
N = 25
[controllers.smlc_plug]
feedback = "lti_pd"
Lambda = 1466.0
KL = 0.050745
N = 25
)");
  const an::ConvergenceReport paper = predict(s, "smlc");
  const an::ConvergenceReport plug = predict(s, "smlc_plug");
  EXPECT_NEAR(plug.exact.factor_per_period / paper.exact.factor_per_period, 1.0, 1e-5);
  EXPECT_NEAR(plug.frequency.phase_limit_hz, paper.frequency.phase_limit_hz,
              1e-9 + 0.01 * paper.frequency.phase_limit_hz);  // one grid step of the scan
  EXPECT_EQ(plug.verdict, an::Verdict::kConverges);
  EXPECT_EQ(plug.natural_gain_definition, "K_L h |G(1/T)|");
  // K |G(f0)| = |T(f0)| ~ 1 at 60 Hz: the natural gains agree to a few percent.
  EXPECT_NEAR(plug.natural_gain / paper.natural_gain, 1.0, 0.05);
  expect_prediction_matches("paper PD as lti, surface plug-in", s, "smlc_plug", 8, 0.01);
}

// Loop 2: a PD with a derivative filter (the PID designer, ki = 0) at one rate with a
// one-sample sensor delay; the plug-in learns from the surface e' + Lambda e (not the
// baseline's own output) at the plant input; Gamma = 0, so the surface's integral is left out
// of G. Tolerance: as loop 1 (1 %, the subdominant share of the ratio over 8 windows).
const std::string kSurfaceLoop = R"(name = "t"
sample_rate_hz = 100000.0
duration_periods = 120
[sensor]
delay_samples = 1
[record]
signals = ["e"]
[controllers.pid]
type = "lti"
design = "pid"
kp = 0.0496
ki = KI
kd = 3.383e-5
tf_s = 8e-6
[controllers.smlc_pid]
feedback = "pid"
learn_from = "surface"
Lambda = 1466.0
Gamma = GAMMA
KL = 0.02
N = 20
)";

std::string surface_loop(const std::string& ki, const std::string& gamma) {
  std::string t = kSurfaceLoop;
  t.replace(t.find("KI"), 2, ki);
  t.replace(t.find("GAMMA"), 5, gamma);
  return t;
}

TEST(PluginConvergence, PdSurfacePluginWithSensorDelay) {
  const sc::Scenario s = load(surface_loop("0.0", "0.0"));
  expect_prediction_matches("PD + filter, surface plug-in, sensor delay 1", s, "smlc_pid", 8, 0.01);
}

// With the PID's integral and a surface plug-in (Gamma matched to the PID or not), the basis'
// mean and the PID's integrator reject the same constant: w~ = c0 with the integrator at
// -c0/ki is an equilibrium for every c0 (y = 0, s = 0), an eigenvalue 1 of the period map. The
// analysis says MARGINAL (to rounding): that direction neither decays nor grows, so noise makes
// it drift. With s = the PID's output (loop 3) the integrator is in s and the mean decays.
TEST(PluginConvergence, PidIntegralAndSurfacePluginShareADirection) {
  for (const char* gamma : {"0.0", "443393.0"}) {
    const an::ConvergenceReport r = predict(load(surface_loop("15.0", gamma)), "smlc_pid");
    EXPECT_EQ(r.verdict, an::Verdict::kMarginal) << "Gamma = " << gamma;
    // The factor is 1 to rounding (|factor - 1| <= 1e-12 is the verdict's own rule).
    EXPECT_NEAR(r.exact.factor_per_period, 1.0, 1e-12);
  }
}

// Loop 3: the issue's multirate loop: a PID at the PES rate (50 kHz), two notches and the plant
// input at Ts/2 with the exact input delay, w~ injected through the notches, s = the PID's
// output. Tolerance: as loop 1.
TEST(PluginConvergence, PidNotchMultirateExactDelay) {
  const sc::Scenario s = load(R"(name = "t"
sample_rate_hz = 50000.0
duration_periods = 120
[plant]
substeps = 2
delay_model = "exact"
[record]
signals = ["e"]
)" + kPid + R"(filters = ["n1", "n2"]
[blocks.n1]
design = "notch"
frequency_hz = 5200.0
zeta_num = 0.02
zeta_den = 0.3
rate_hz = 100000.0
[blocks.n2]
design = "notch"
frequency_hz = 6100.0
zeta_num = 0.01
zeta_den = 0.3
rate_hz = 100000.0
[controllers.smlc_pid]
feedback = "pid"
learn_from = "feedback"
inject = "before_filters"
KL = 1000.0
N = 25
)");
  const an::ConvergenceReport r = predict(s, "smlc_pid");
  // s = C e and w~ through the notches: G = the complementary sensitivity, G(1) = 1.
  EXPECT_EQ(r.verdict, an::Verdict::kConverges);
  expect_prediction_matches("PID + notches at Ts/2, exact delay", s, "smlc_pid", 8, 0.01);
}

// The CLI's analyze and run paths: a plug-in gets its factor, not a refusal.
TEST(PluginConvergence, RunPredictsThePluginsFactor) {
  sc::Scenario s = load(R"(name = "t"
sample_rate_hz = 50000.0
duration_periods = 2
[plant]
substeps = 2
)" + kPid + R"(
[controllers.smlc_pid]
feedback = "pid"
KL = 2956.0
N = 25
learn_from = "feedback"
)");
  const sc::RunOutput out = sc::run_scenario(s, sc::RunOptions{});
  bool found = false;
  for (const auto& c : out.controllers) {
    if (c.name != "smlc_pid") continue;
    found = true;
    ASSERT_TRUE(c.convergence.has_value()) << c.convergence_error.value_or("");
    EXPECT_GT(c.convergence->exact.factor_per_period, 0.0);
  }
  EXPECT_TRUE(found);
  for (const auto& w : out.warnings) EXPECT_EQ(w.find("not available"), std::string::npos) << w;
}

}  // namespace
