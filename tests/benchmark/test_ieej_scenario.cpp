// The IEEJ benchmark's plant as a scenario key (plant.type = "ieej_v1", plant.case) and the
// benchmark's loop written as an ordinary scenario (scenarios/ieej/ieej_case.toml), checked
// against the benchmark command's own dedicated loop (src/benchmark/simulate.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "smlc/benchmark/ieej.hpp"
#include "smlc/plant/ieej.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace fs = std::filesystem;
namespace sc = smlc::scenario;
namespace ieej = smlc::ieej;

namespace {

const fs::path kScenarioDir = fs::path(SMLC_SOURCE_DIR) / "scenarios" / "ieej";

std::string plant_scenario(const std::string& plant_keys) {
  return "name = \"t\"\nsample_rate_hz = 26400.0\nduration_periods = 2\n[disturbance]\n"
         "f0_hz = 120.0\n[plant]\n" +
         plant_keys + "\n[controllers.pd]\nK = 1e-7\nLambda = 1000.0\n";
}

sc::LoadResult load_text(const std::string& text) {
  sc::LoadOptions o;
  o.check_closed_loop = false;  // these tests look at the plant only
  return sc::load_scenario_text(text, "t.toml", fs::temp_directory_path(), o);
}

// The scenario of the benchmark, noise-free and without the harmonics (their phases come from
// different streams in the two loops): the RRO table alone, `revolutions` revolutions.
sc::LoadResult repeatable_only(int revolutions, int plant_case) {
  sc::LoadOptions o;
  o.overrides = {"duration_periods=" + std::to_string(revolutions),
                 "plant.case=" + std::to_string(plant_case),
                 "sensor.noise_std_um=0.0",
                 "disturbance.input_noise_std_a=0.0",
                 "runout.harmonic_amplitudes_um=[0.0, 0.0, 0.0]",
                 "flutter.gains=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"};
  return sc::load_scenario(kScenarioDir / "ieej_case.toml", o);
}

}  // namespace

TEST(IeejScenario, PlantCaseIsTheBenchmarksDiscretePlantInUm) {
  for (const int c : {1, 15, 30}) {
    const auto r =
        load_text(plant_scenario("type = \"ieej_v1\"\nsubsteps = 2\ncase = " + std::to_string(c)));
    ASSERT_TRUE(r.ok()) << r.problems_text();
    const smlc::StateSpace got = sc::discrete_plant(*r.scenario);
    const smlc::StateSpace want = ieej::ieej_discrete(ieej::ieej_case(c), ieej::kFastSampleTimeS);
    ASSERT_EQ(got.nstates(), 15) << "14 modal states and the stored input of the 10 us delay";
    // Same arithmetic on the same numbers (the scenario's plant is the benchmark's, its output
    // scaled to um): equal to the last bit except the product by the pitch.
    EXPECT_EQ(got.A(), want.A());
    EXPECT_EQ(got.B(), want.B());
    EXPECT_EQ(got.C(), want.C() * ieej::kTrackPitchUm);
    EXPECT_DOUBLE_EQ(got.dt(), ieej::kFastSampleTimeS);
  }
}

TEST(IeejScenario, BadPlantKeysAreRefusedWithTheKeyAndTheRule) {
  const auto big = load_text(plant_scenario("type = \"ieej_v1\"\ncase = 31"));
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.problems_text().find("plant.case"), std::string::npos) << big.problems_text();
  const auto vcm = load_text(plant_scenario("type = \"vcm\"\ncase = 2"));
  ASSERT_FALSE(vcm.ok());
  EXPECT_NE(vcm.problems_text().find("applies only to plant.type = ieej_v1"), std::string::npos)
      << vcm.problems_text();
  const auto delay = load_text(plant_scenario("type = \"ieej_v1\"\ndelay_s = 2e-5"));
  ASSERT_FALSE(delay.ok());
  EXPECT_NE(delay.problems_text().find("plant.delay_s"), std::string::npos)
      << delay.problems_text();
}

TEST(IeejScenario, ResolvedConfigurationReloadsToTheSameScenario) {
  sc::LoadOptions o;
  o.overrides = {"plant.case=17"};
  const auto r = sc::load_scenario(kScenarioDir / "ieej_case.toml", o);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const auto again = sc::load_scenario_text(sc::to_toml(*r.scenario), "again.toml", kScenarioDir);
  ASSERT_TRUE(again.ok()) << again.problems_text();
  EXPECT_EQ(sc::to_json(*again.scenario), sc::to_json(*r.scenario));
  EXPECT_EQ(again.scenario->plant.ieej_case, 17);
}

// The general simulator (LtiController chain at two rates, ieej_v1 plant, sensor-side table)
// against the benchmark's dedicated loop (per-mode blocks, its own notches and PID), noise-free:
// two implementations of the same loop.
TEST(IeejScenario, BaselineScenarioEqualsTheBenchmarkLoop) {
  constexpr int kRevs = 40;
  const std::vector<double> table =
      ieej::load_rro_table(kScenarioDir / "data" / "rro_generated_seed1.csv");
  for (const int c : {1, 15}) {
    const auto r = repeatable_only(kRevs, c);
    ASSERT_TRUE(r.ok()) << r.problems_text();
    const auto run = sc::run_scenario(*r.scenario);
    const auto& m = run.controllers[0].metrics;
    ASSERT_EQ(run.controllers[0].name, "pid");
    ASSERT_TRUE(m.repeatable.has_value());
    ieej::RunOptions o;
    o.revolutions = kRevs;
    o.noise = false;
    o.harmonics = false;
    const ieej::CaseMetrics b = ieej::simulate_case(ieej::ieej_case(c), table, nullptr, o);
    ASSERT_EQ(m.repeatable->revolutions, b.revolutions_used);
    const double got_pct = 100.0 * m.repeatable->rpe_pp / ieej::kTrackPitchUm;
    // Both discretise with the exact ZOH (expm) but in a different form (one 15-state system
    // against seven 3-state blocks, notches as given against the same numbers in a chain), so
    // the two agree to rounding accumulated over 40 revolutions, not bit for bit: 1e-9 relative.
    EXPECT_NEAR(got_pct, b.rpe_pp_pct, 1e-9 * b.rpe_pp_pct) << "case " << c;
    EXPECT_NEAR(100.0 * m.repeatable->nrpe_3sigma / ieej::kTrackPitchUm, b.nrpe_3sigma_pct,
                1e-9 * b.rpe_pp_pct + 1e-12)
        << "case " << c;
  }
}

// The same for the SMLC plug-in of the scenario against the benchmark's tuned plug-in.
TEST(IeejScenario, PlugInScenarioEqualsTheBenchmarkLoop) {
  constexpr int kRevs = 40;
  const std::vector<double> table =
      ieej::load_rro_table(kScenarioDir / "data" / "rro_generated_seed1.csv");
  const auto r = repeatable_only(kRevs, 1);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const auto run = sc::run_scenario(*r.scenario);
  ASSERT_EQ(run.controllers[1].name, "smlc");
  const auto& m = *run.controllers[1].metrics.repeatable;
  ieej::RunOptions o;
  o.revolutions = kRevs;
  o.noise = false;
  o.harmonics = false;
  const ieej::PlugInConfig p = ieej::tuned_plugin();
  const ieej::CaseMetrics b = ieej::simulate_case(ieej::ieej_case(1), table, &p, o);
  const double got_pct = 100.0 * m.rpe_pp / ieej::kTrackPitchUm;
  // The general LearningPlugin (SMLC kernel, s = the PID's output, w~ before the notches)
  // against the benchmark's own update written on the kernel's regressor: the same law, so the
  // same RPEpp to the rounding of the two plant forms (seen: 3e-15 relative), 1e-9 here.
  EXPECT_NEAR(got_pct, b.rpe_pp_pct, 1e-9 * b.rpe_pp_pct);
  // And the learning did something: well below the baseline's RPEpp after 40 revolutions.
  const auto& base = *run.controllers[0].metrics.repeatable;
  EXPECT_LT(m.rpe_pp, 0.9 * base.rpe_pp);
}
