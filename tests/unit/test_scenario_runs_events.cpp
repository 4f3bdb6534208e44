// Scenario [[runs]] and [[events]] (docs/scenario.md): every run of a file loads and validates;
// the messages name the dotted key (runs[i] / events[i], from 1), the value at full precision
// and the rule with its unit; an event run equals the C++ fault rig (src/faults) sample for
// sample; the resolved form with events and runs reloads to the same text; every scenario file
// of the repository validates.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../../src/faults/rig.hpp"
#include "scenario_files.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace fs = std::filesystem;
namespace sc = smlc::scenario;

namespace {

// The fault rig's set-up (src/faults/rig.hpp) as a scenario.
const char* kRig = R"(sample_rate_hz = 100000
duration_periods = 40
[plant]
type = "vcm"
delay_model = "pade"
pade_order = 3
[controllers.pd]
K = 3.383e-5
Lambda = 1466.0
[controllers.smlc]
K = 3.383e-5
Lambda = 1466.0
KL = 0.1
N = 25
sp_over_h = 1.5
)";

fs::path write(const std::string& name, const std::string& text) {
  const fs::path dir =
      fs::temp_directory_path() / ("smlc_runs_events_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string problems(const std::string& text) {
  return sc::load_scenario_runs(write("p.toml", text)).problems_text();
}

void expect_has(const std::string& all, const std::string& part) {
  EXPECT_NE(all.find(part), std::string::npos) << "expected: " << part << "\nin:\n" << all;
}

// The run options of the event tests: the simulation and its metrics only.
sc::RunOptions sim_only() {
  sc::RunOptions ro;
  ro.analyze = false;
  ro.psd = false;
  return ro;
}

// A scenario with events, run as written and with its events removed.
struct EventRuns {
  sc::Scenario scenario;
  sc::RunOutput with, without;
};

// Loads `text` as file `name` (it must be valid) into `r` and runs it both ways; call it
// through ASSERT_NO_FATAL_FAILURE.
void run_with_and_without(const std::string& name, const std::string& text, EventRuns& r) {
  const sc::LoadResult lr = sc::load_scenario(write(name, text));
  ASSERT_TRUE(lr.ok()) << lr.problems_text();
  r.scenario = *lr.scenario;
  r.with = sc::run_scenario(r.scenario, sim_only());
  sc::Scenario clean = r.scenario;
  clean.events.clear();
  r.without = sc::run_scenario(clean, sim_only());
}

}  // namespace

TEST(ScenarioRuns, EachRunIsTheFileWithItsSet) {
  const sc::RunsLoadResult r =
      sc::load_scenario_runs(fs::path(SMLC_SOURCE_DIR) / "scenarios/fig8.toml");
  ASSERT_TRUE(r.ok()) << r.problems_text();
  ASSERT_EQ(r.scenarios.size(), 5u);
  ASSERT_EQ(r.runs.size(), 5u);
  const double f0[] = {1, 5, 10, 20, 50};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(r.scenarios[i].run, r.runs[i].name);
    EXPECT_EQ(r.scenarios[i].disturbance.f0_hz, f0[i]);
    EXPECT_TRUE(r.scenarios[i].runs.empty());  // a run is one scenario
  }
  // --set comes after the run's own set.
  sc::LoadOptions o;
  o.overrides = {"disturbance.f0_hz=2"};
  const sc::RunsLoadResult s =
      sc::load_scenario_runs(fs::path(SMLC_SOURCE_DIR) / "scenarios/fig8.toml", o);
  ASSERT_TRUE(s.ok()) << s.problems_text();
  for (const auto& x : s.scenarios) EXPECT_EQ(x.disturbance.f0_hz, 2.0);
}

TEST(ScenarioRuns, ProblemsNameTheRunAndItsKey) {
  const std::string base = std::string(kRig);
  std::string all =
      problems(base + "[[runs]]\nname = \"a\"\nset = [\"controllers.smlc.N=4000\"]\n" +
               "[[runs]]\nname = \"a\"\n[[runs]]\nsett = []\nname = \"b/c\"\n" +
               "[[runs]]\nname = \"d\"\nset = [\"N4000\"]\n");
  expect_has(all, "p.toml:20:1: runs[2].name = \"a\": duplicate run name");
  expect_has(all, "runs[3].sett = []: unknown key (did you mean runs[3].set?)");
  expect_has(all, "runs[3].name = \"b/c\": must be 1 to 48 characters of ASCII letters");
  expect_has(all, "runs[4].set = \"N4000\": every entry must be \"key=value\"");
  // A valid file whose run sets a bad value: the message has the run and the set's position.
  all = problems(base + "[[runs]]\nname = \"big_n\"\nset = [\"controllers.smlc.N=4000\"]\n");
  expect_has(all, "p.toml:18:1: run big_n: controllers.smlc.N = 4000: must be <= T/dt");
  all = problems("runs = 3\n" + base);  // a top-level key: before the first table
  expect_has(all, "runs = 3: must be an array of tables ([[runs]] sections)");
}

TEST(ScenarioEvents, MessagesNameTheEventKeyValueAndRule) {
  const std::string base = std::string(kRig);
  const std::string all =
      problems(base +
               "[[events]]\nkind = \"dropout\"\ntime_s = 0.1\n"                            // 1
               "[[events]]\nkind = \"sensor_dropout\"\ntime_s = 0.1\n"                     // 2
               "[[events]]\nkind = \"sensor_dropout\"\ntime_s = 0.1\nsamples = 0\n"        // 3
               "[[events]]\nkind = \"measurement_glitch\"\ntime_s = 0.9\nsize_um = 1.0\n"  // 4
               "[[events]]\nkind = \"actuator_limit\"\ntime_periods = 3\ntime_s = 0.1\n"
               "limit_a = 0.5\n"  // 5
               "[[events]]\nkind = \"disturbance_scale\"\ntime_s = 0.1\nfactor = 2.0\n"
               "samples = 3\n"                                                                // 6
               "[[events]]\nkind = \"controller_period\"\ntime_s = 0.1\nperiod_s = 0.0001\n"  // 7
               "[[events]]\nkind = \"controller_period\"\ntime_s = 0.1\nperiod_s = 0.02\n"
               "controller = \"pd\"\n"                                                          // 8
               "[[events]]\nkind = \"disturbance_frequency\"\ntime_s = 0.1\nf0_hz = 20000.0\n"  // 9
               "[[events]]\nkind = \"measurement_glitch\"\nsize_um = 1.0\n"           // 10
               "[[events]]\nkind = \"sensor_dropout\"\ntime_s = 0.1\nsmples = 3\n");  // 11
  expect_has(all,
             "events[1].kind = \"dropout\": must be one of sensor_dropout, measurement_glitch");
  expect_has(all, "events[2].samples = (missing): required with kind = \"sensor_dropout\"");
  expect_has(all, "events[3].samples = 0: must be >= 1 samples");
  expect_has(all,
             "events[4].time_s = 0.90000000000000002: must be < the duration "
             "0.66666666666666663 s (the event falls on tick 90000 of 66667)");
  expect_has(all, "events[5].time_periods = 3: give either time_s (s) or time_periods");
  expect_has(all, "events[6].samples = 3: applies to kind = \"sensor_dropout\" only");
  expect_has(all,
             "events[7].period_s = 0.0001: controllers.smlc needs T/N >= dt = "
             "1.0000000000000001e-05 s with N = 25");
  expect_has(all,
             "events[8].controller = \"pd\": must name a learning controller of the "
             "scenario (smlc)");
  expect_has(all,
             "events[9].f0_hz = 20000: harmonic 4 x f0_hz = 80000 Hz must be below the "
             "Nyquist frequency sample_rate_hz / 2 = 50000 Hz");
  expect_has(all, "events[10].time_s = (missing): required: when the event happens");
  expect_has(all, "events[11].smples = 3: unknown key (did you mean events[11].samples?)");
  const std::string pd_only = problems(
      "[controllers.pd]\nK = 3.383e-5\nLambda = 1466.0\n"
      "[[events]]\nkind = \"controller_period\"\ntime_s = 0.1\nperiod_s = 0.0167\n");
  expect_has(pd_only,
             "p.toml:5:1: events[1].kind = \"controller_period\": needs a learning controller");
  // Positions: the file line of the key.
  expect_has(all, "p.toml:19:1: events[2].");
}

// A sensor dropout of 10 samples at the start of period 30, as the fault rig does it by hand
// (src/faults/rig.hpp Bench: NaN measurements for ticks [k, k + 10)): the scenario's event
// gives the same true error, sample for sample and bit for bit, and the same per-period RMS,
// for both controllers. Same plant, gains, disturbance and tick order; the rig and the
// simulator accumulate the squares in the same order, so the 1e-12 relative on the RMS only
// absorbs a different summation grouping, if any.
TEST(ScenarioEvents, SensorDropoutEqualsTheFaultRig) {
  namespace fd = smlc::faults::detail;
  const std::string text =
      std::string(kRig) +
      "[disturbance]\nf0_hz = 60.0\n"
      "[[events]]\nkind = \"sensor_dropout\"\ntime_periods = 30\nsamples = 10\n";
  EventRuns r;
  ASSERT_NO_FATAL_FAILURE(run_with_and_without("dropout.toml", text, r));
  ASSERT_EQ(r.scenario.events.size(), 1u);
  EXPECT_EQ(r.scenario.events[0].tick, 50000);  // ceil(30 x 100 kHz / 60 Hz)
  const sc::RunOutput& out = r.with;
  fd::Bench b(fd::vcm_plant(), fd::d1(), fd::pd_config(), fd::smlc_config());
  std::vector<double> e_pd, e_smlc;  // the rig's true error, every tick
  b.observe = [&](std::int64_t, const smlc::sim::TickValues& p, const smlc::sim::TickValues& q) {
    e_pd.push_back(p.e_um);
    e_smlc.push_back(q.e_um);
  };
  b.run_to_period(30);
  b.nan_until = b.k + 10;
  b.run_to_period(40);
  ASSERT_EQ(out.sim.controllers.size(), 2u);
  const auto& pd = out.sim.controllers[0].period_rms_um;
  const auto& sm = out.sim.controllers[1].period_rms_um;
  ASSERT_EQ(pd.size(), 40u);
  ASSERT_EQ(b.pd_stats.rms_um.size(), 40u);
  for (std::size_t j = 0; j < 40; ++j) {
    EXPECT_NEAR(pd[j], b.pd_stats.rms_um[j], 1e-12 * b.pd_stats.rms_um[j]) << "period " << j;
    EXPECT_NEAR(sm[j], b.smlc_stats.rms_um[j], 1e-12 * b.smlc_stats.rms_um[j]) << "period " << j;
  }
  EXPECT_EQ(out.sim.controllers[0].nonfinite_measurements, 10);
  // The error sequence itself, sample for sample (recorded at decimation 1): the same
  // arithmetic in the same order, so the same bits.
  const auto& tpd = out.sim.controllers[0].trace.e_um;
  const auto& tsm = out.sim.controllers[1].trace.e_um;
  ASSERT_EQ(tpd.size(), e_pd.size());
  ASSERT_EQ(tsm.size(), e_smlc.size());
  std::size_t differ = 0;
  for (std::size_t k = 0; k < tpd.size(); ++k) differ += tpd[k] != e_pd[k] || tsm[k] != e_smlc[k];
  EXPECT_EQ(differ, 0u);
  // The dropout shows: period 31 (index 30) differs from the same run without it.
  const sc::RunOutput& ref = r.without;
  EXPECT_NE(ref.sim.controllers[1].period_rms_um[30], sm[30]);
  EXPECT_EQ(ref.sim.controllers[1].period_rms_um[29], sm[29]);
}

// Disturbance scale and a glitch: the expected effect. A scale of 0 from period 10 on leaves
// the PD only its decaying transient: the last period's RMS falls far below the run without.
TEST(ScenarioEvents, DisturbanceStepAndGlitchHaveTheirEffect) {
  const std::string text = std::string(kRig) +
                           "[[events]]\nkind = \"disturbance_scale\"\ntime_periods = 10\n"
                           "factor = 0.0\n"
                           "[[events]]\nkind = \"measurement_glitch\"\ntime_s = 0.5\n"
                           "size_um = 0.5\n";
  EventRuns r;
  ASSERT_NO_FATAL_FAILURE(run_with_and_without("step.toml", text, r));
  const auto& with = r.with.sim.controllers[0].period_rms_um;
  const auto& without = r.without.sim.controllers[0].period_rms_um;
  EXPECT_EQ(with[9], without[9]);           // before the step: the same samples
  EXPECT_LT(with[25], 1e-3 * without[25]);  // the PD's error is the disturbance's response
  // The glitch at 0.5 s = tick 50000 (period 30) moves that period only noticeably.
  EXPECT_GT(with[30], with[29]);
}

TEST(ScenarioEvents, ResolvedFormReloadsToTheSameText) {
  const std::string text = std::string(kRig) +
                           "[[events]]\nkind = \"controller_period\"\ntime_s = 0.25\n"
                           "period_s = 0.0167\ncontroller = \"smlc\"\n"
                           "[[events]]\nkind = \"actuator_limit\"\ntime_periods = 2.5\n"
                           "limit_a = 0.05\n"
                           "[[runs]]\nname = \"one\"\nset = [\"seed=3\"]\n";
  const sc::LoadResult a = sc::load_scenario(write("rt.toml", text));
  ASSERT_TRUE(a.ok()) << a.problems_text();
  const std::string toml = sc::to_toml(*a.scenario);
  const sc::LoadResult b = sc::load_scenario(write("rt2.toml", toml));
  ASSERT_TRUE(b.ok()) << b.problems_text() << toml;
  EXPECT_EQ(sc::to_toml(*b.scenario), toml);
  const sc::LoadResult c =
      sc::load_scenario_text(sc::to_json(*a.scenario), "rt.json", ".", {}, true);
  ASSERT_TRUE(c.ok()) << c.problems_text();
  EXPECT_EQ(sc::to_json(*c.scenario), sc::to_json(*a.scenario));
  EXPECT_EQ(a.scenario->events[1].tick, 4167);  // ceil(2.5 x 100 kHz / 60 Hz)
}

// Every scenario file of the repository (and of scenarios/faults/ when present) validates,
// each of its runs included.
TEST(ScenarioFiles, EveryFileValidates) {
  const std::vector<std::string> files = smlc_test::scenario_files();
  for (const std::string& f : files) {
    const sc::RunsLoadResult r = sc::load_scenario_runs(fs::path(SMLC_SOURCE_DIR) / f);
    EXPECT_TRUE(r.ok()) << f << "\n" << r.problems_text();
  }
  EXPECT_GE(files.size(), 10u);
}

// An actuator limit below the disturbance's peak, set and lifted, and a wrong period told to
// the SMLC: each changes the error from its tick on and not before.
TEST(ScenarioEvents, ActuatorLimitAndControllerPeriodHaveTheirEffect) {
  const std::string text = std::string(kRig) +
                           "[[events]]\nkind = \"actuator_limit\"\ntime_periods = 10\n"
                           "limit_a = 0.005\n"
                           "[[events]]\nkind = \"actuator_limit\"\ntime_periods = 12\n"
                           "limit_a = 0.0\n"
                           "[[events]]\nkind = \"controller_period\"\ntime_periods = 20\n"
                           "period_s = 0.0175\ncontroller = \"smlc\"\n";
  EventRuns r;
  ASSERT_NO_FATAL_FAILURE(run_with_and_without("limit.toml", text, r));
  const sc::RunOutput& out = r.with;
  const sc::RunOutput& ref = r.without;
  const auto& pd = out.sim.controllers[0].period_rms_um;
  const auto& pd0 = ref.sim.controllers[0].period_rms_um;
  EXPECT_EQ(pd[9], pd0[9]);
  EXPECT_GT(pd[10], 2 * pd0[10]);  // |u| <= 5 mA against a 17 mA peak disturbance
  // The period event against the same run with the limit events only.
  sc::Scenario limits_only = r.scenario;
  limits_only.events.pop_back();
  const sc::RunOutput ref2 = sc::run_scenario(limits_only, sim_only());
  const auto& sm = out.sim.controllers[1].period_rms_um;
  const auto& sm0 = ref2.sim.controllers[1].period_rms_um;
  EXPECT_EQ(sm[19], sm0[19]);
  // T told 5 % long: the learned feedforward slides against the disturbance (RMS up by far
  // more than 10x over the converged level).
  EXPECT_GT(sm[39], 10 * sm0[39]);
}
