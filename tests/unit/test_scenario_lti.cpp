// Scenario files with feedback blocks (docs/controller.md section 11, docs/scenario.md): lti
// controllers (inline, designed, from a file or a .mat), chains at stated rates, the learning
// plug-in; the paper's PD as an lti controller against the built-in PD; every block rule with
// its message (the CLI's exit 2 and the .mat cases: test_cli.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "smlc/disturbance/disturbance.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace sc = smlc::scenario;
namespace fs = std::filesystem;
namespace {

// The example's plant and disturbance, the paper's PD (fig5's gains), 4 periods at 100 kHz.
const std::string kHead = R"(name = "t"
sample_rate_hz = 100000.0
duration_periods = 4
[record]
signals = ["e", "u", "w", "s"]
[controllers.pd]
K = 3.383e-5
Lambda = 1466.0
)";

// The same PD as C(z) = K (fs + Lambda) - K fs z^-1.
const std::string kLtiPd = R"(
[controllers.lti_pd]
type = "lti"
design = "tf"
num = [3.43259478, -3.383]
den = [1.0, 0.0]
dt_s = 1e-5
)";

/// The simulation alone: no convergence analysis, no spectra.
sc::RunOptions sim_only() {
  sc::RunOptions o;
  o.analyze = false;
  o.psd = false;
  return o;
}

sc::LoadResult load(const std::string& text, const fs::path& base = SMLC_SOURCE_DIR) {
  return sc::load_scenario_text(text, "t.toml", base);
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b, double& scale) {
  double m = 0;
  scale = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    m = std::max(m, std::abs(a[i] - b[i]));
    scale = std::max(scale, std::abs(b[i]));
  }
  return a.size() == b.size() ? m : INFINITY;
}

TEST(ScenarioLti, PaperPdAsLtiGivesTheBuiltInPdsError) {
  const sc::LoadResult r = load(kHead + kLtiPd);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::RunOutput out = sc::run_scenario(*r.scenario, sim_only());
  ASSERT_EQ(out.sim.controllers.size(), 2u);
  const auto& lti =
      out.sim.controllers[0].name == "lti_pd" ? out.sim.controllers[0] : out.sim.controllers[1];
  const auto& pd =
      out.sim.controllers[0].name == "pd" ? out.sim.controllers[0] : out.sim.controllers[1];
  double scale = 0;
  const double d = max_abs_diff(lti.trace.e_um, pd.trace.e_um, scale);
  // Issue 12: 1e-12 relative. Per sample the two differ by the rounding of the same three-term
  // sum (1e-16 relative of K fs e); the stable loop does not amplify it beyond its sensitivity.
  EXPECT_LE(d, 1e-12 * scale);
  EXPECT_GT(scale, 0.0);
}

TEST(ScenarioLti, ThePluginOnThePaperPdLearnsAsTheBuiltInSmlc) {
  const std::string text = kHead + kLtiPd + R"(
[controllers.smlc]
K = 3.383e-5
Lambda = 1466.0
KL = 0.1
N = 25
[controllers.smlc_plug]
feedback = "lti_pd"
Lambda = 1466.0
KL = 0.1
N = 25
)";
  const sc::LoadResult r = load(text);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::RunOutput out = sc::run_scenario(*r.scenario, sim_only());
  const auto find = [&](const std::string& n) -> const smlc::sim::ControllerResult& {
    for (const auto& c : out.sim.controllers) {
      if (c.name == n) return c;
    }
    throw std::logic_error(n);
  };
  double scale = 0;
  const double de = max_abs_diff(find("smlc_plug").trace.e_um, find("smlc").trace.e_um, scale);
  // u differs by rounding each sample (-K s against the block's sum); the learned w~ follows
  // the same s: after 4 periods the errors agree to far better than 1e-9 of their peak.
  EXPECT_LE(de, 1e-9 * scale);
  const double dw = max_abs_diff(find("smlc_plug").trace.w_a, find("smlc").trace.w_a, scale);
  EXPECT_LE(dw, 1e-9 * scale);
  EXPECT_GT(scale, 0.0);
  // The resolved configuration reruns as the same scenario.
  const sc::LoadResult again =
      sc::load_scenario_text(sc::to_toml(*r.scenario), "r.toml", SMLC_SOURCE_DIR);
  ASSERT_TRUE(again.ok()) << again.problems_text();
  EXPECT_EQ(sc::to_json(*again.scenario), sc::to_json(*r.scenario));
}

TEST(ScenarioLti, PidWithNotchesAtTwiceTheRate) {
  const std::string text = R"(name = "t"
sample_rate_hz = 50000.0
duration_periods = 3
[plant]
substeps = 2
[controllers.pid]
type = "lti"
design = "pid"
kp = 0.0496
ki = 15.0
kd = 3.383e-5
tf_s = 8e-6
filters = ["n1", "n2"]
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
KL = 2956.0
N = 25
)";
  const sc::LoadResult r = load(text);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::Scenario& s = *r.scenario;
  ASSERT_EQ(s.blocks.size(), 2u);
  EXPECT_EQ(s.blocks[0].rate_divisor, 2);
  EXPECT_DOUBLE_EQ(s.blocks[0].prewarp_hz, 5200.0);  // tustin prewarped at the notch
  const std::vector<sc::DiscreteBlock> chain = sc::controller_blocks(s, s.controllers[0]);
  ASSERT_EQ(chain.size(), 3u);
  EXPECT_DOUBLE_EQ(chain[1].sys.dt(), 1e-5);
  // The lifted loop from w~ to s is stable (the loader's check) and has unit DC gain: with
  // s = C e and w~ injected before the filters (unit DC gain), s/w~ = T(1) = 1 (integral action).
  const smlc::StateSpace loop = sc::lifted_feedback_loop(s, s.controllers[1]);
  EXPECT_TRUE(smlc::is_stable(loop));
  const smlc::Matrix dc = smlc::dcgain(loop);
  EXPECT_NEAR(dc(1, 0), 1.0, 1e-9);  // an integrator makes T(1) = 1 exactly; rounding only
  const sc::RunOutput out = sc::run_scenario(s, sim_only());
  for (const auto& c : out.sim.controllers) {
    EXPECT_EQ(c.status, smlc::sim::RunStatus::kOk) << c.name;
  }
  // The resolved configuration reloads to the same one.
  const sc::LoadResult again = sc::load_scenario_text(sc::to_toml(s), "r.toml", SMLC_SOURCE_DIR);
  ASSERT_TRUE(again.ok()) << again.problems_text();
  EXPECT_EQ(sc::to_json(*again.scenario), sc::to_json(s));
}

// A PID and a notch on the paper's VCM under Eq. (23)'s disturbance: the simulator's true error
// against the lifted loop's response to the same d (input 1), at one rate and with the plant
// and the notch at Ts/2.
void expect_lifted_is_simulated(const std::string& rates, const std::string& notch_rate) {
  const std::string text = R"(name = "t"
duration_periods = 2
)" + rates + R"(
[record]
signals = ["e"]
[controllers.pid]
type = "lti"
design = "pid"
kp = 0.0496
ki = 15.0
kd = 3.383e-5
tf_s = 8e-6
filters = ["n1"]
[blocks.n1]
design = "notch"
frequency_hz = 5200.0
zeta_num = 0.02
zeta_den = 0.3
)" + notch_rate;
  const sc::LoadResult r = load(text);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::Scenario& s = *r.scenario;
  const smlc::sim::SimulationSpec spec = sc::simulation_spec(s);
  const smlc::sim::SimulationResult sim = smlc::sim::simulate(spec);
  std::vector<double> d(static_cast<std::size_t>(spec.ticks));
  smlc::SignalGenerator gen(spec.input_disturbance, spec.sample_rate_hz, spec.seed,
                            "input_disturbance");
  gen.fill(d);
  smlc::Matrix u = smlc::Matrix::Zero(2, spec.ticks);
  for (std::int64_t k = 0; k < spec.ticks; ++k) u(1, k) = d[static_cast<std::size_t>(k)];
  const smlc::TimeResponse lifted =
      smlc::forced_response(sc::lifted_feedback_loop(s, s.controllers[0]), u);
  double worst = 0, scale = 0;
  const std::vector<double>& e = sim.controllers[0].trace.e_um;
  ASSERT_EQ(static_cast<std::int64_t>(e.size()), spec.ticks);
  for (std::int64_t k = 0; k < spec.ticks; ++k) {
    worst = std::max(worst, std::abs(e[static_cast<std::size_t>(k)] - lifted.outputs(0, k)));
    scale = std::max(scale, std::abs(lifted.outputs(0, k)));
  }
  // The same linear loop in two realisations (the simulator's modal plant and the kernel's
  // blocks against dense matrices): rounding only, amplified by at most the loop's condition.
  EXPECT_LE(worst, 1e-9 * scale);
  EXPECT_GT(scale, 0.0);
}

TEST(ScenarioLti, TheLiftedLoopIsTheSimulatedLoop) {
  expect_lifted_is_simulated("sample_rate_hz = 100000.0\n", "");
  expect_lifted_is_simulated("sample_rate_hz = 50000.0\n[plant]\nsubsteps = 2\n",
                             "rate_hz = 100000.0\n");
}

TEST(ScenarioLti, BlockRulesNameKeyAndRule) {
  const auto text_of = [](const std::string& extra) {
    return kHead + "[controllers.c]\ntype = \"lti\"\ndesign = \"pid\"\nkp = 0.01\n" + extra;
  };
  const auto problems = [&](const std::string& extra) {
    return load(text_of(extra)).problems_text();
  };
  EXPECT_NE(problems("filters = [\"n\"]\n[blocks.n]\ndesign = \"notch\"\nfrequency_hz = 60000.0\n"
                     "zeta_num = 0.1\nzeta_den = 0.5\n")
                .find("blocks.n.frequency_hz = 60000: must be below the block's Nyquist "
                      "frequency rate_hz/2 = 50000 Hz"),
            std::string::npos)
      << problems("");
  EXPECT_NE(problems("filters = [\"u\"]\n[blocks.u]\ndesign = \"tf\"\nnum = [1.0]\n"
                     "den = [1.0, -1.5]\ndt_s = 1e-5\n")
                .find("blocks.u = pole of modulus 1.5: unstable block"),
            std::string::npos);
  EXPECT_NE(problems("filters = [\"i\"]\n[blocks.i]\ndesign = \"tf\"\nnum = [1.0, 2.0, 3.0]\n"
                     "den = [1.0, 0.5]\n")
                .find("blocks.i.num = 2 > 1: improper"),
            std::string::npos);
  EXPECT_NE(problems("rate_hz = 150000.0\n")
                .find("controllers.c.rate_hz = 150000: must be sample_rate_hz = 100000 Hz "
                      "times an integer m"),
            std::string::npos);
  EXPECT_NE(problems("rate_hz = 200000.0\n")
                .find("controllers.c.rate_hz = 200000: the block runs at Ts/2, which must "
                      "divide the plant's step Ts/1"),
            std::string::npos);
  EXPECT_NE(problems("filters = [\"nope\"]\n")
                .find("controllers.c.filters = \"nope\": no [blocks.nope] table"),
            std::string::npos);
  EXPECT_NE(problems("zeta_num = 0.5\n")
                .find("controllers.c.zeta_num = 0.5: applies only to "
                      "design = notch"),
            std::string::npos);
  EXPECT_NE(load(kHead + "[controllers.c]\ndesign = \"pid\"\n")
                .problems_text()
                .find("controllers.c = {...}: controller names must start with pd"),
            std::string::npos);
  EXPECT_NE(load(kHead + "[controllers.smlc]\nfeedback = \"zz\"\nK = 1.0\nLambda = 1.0\n"
                         "KL = 0.1\nN = 25\n")
                .problems_text()
                .find("controllers.smlc.feedback = \"zz\": must name an lti controller"),
            std::string::npos);
}

}  // namespace
