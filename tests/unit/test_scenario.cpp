// Scenario files: every validation rule with its message as printed, precedence of defaults <
// file < --set, the resolved configuration reloading to the same one, and the key table in
// docs/scenario.md.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "smlc/io/files.hpp"
#include "smlc/scenario/keys.hpp"
#include "smlc/scenario/scenario.hpp"

namespace sc = smlc::scenario;
namespace {

// A valid base scenario (the example's gains); tests append to it or override with --set.
const std::string kBase = R"(name = "t"
sample_rate_hz = 100000.0
duration_periods = 4
[controllers.pd]
K = 3.2031e-5
Lambda = 1466.08
[controllers.smlc]
K = 3.2031e-5
Lambda = 1466.08
KL = 0.096093
N = 25
sp_over_h = 1.5
)";

sc::LoadResult load(const std::string& text, std::vector<std::string> sets = {},
                    bool closed_loop = false) {
  sc::LoadOptions o;
  o.overrides = std::move(sets);
  o.check_closed_loop = closed_loop;
  return sc::load_scenario_text(text, "t.toml", SMLC_SOURCE_DIR, o);
}

// The full text of every problem, one per line.
std::string problems(const std::string& text, std::vector<std::string> sets = {},
                     bool closed_loop = false) {
  return load(text, std::move(sets), closed_loop).problems_text();
}

TEST(Scenario, BaseIsValid) {
  const auto r = load(kBase, {}, true);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  EXPECT_TRUE(r.problems.empty()) << r.problems_text();
  const sc::Scenario& s = *r.scenario;
  ASSERT_EQ(s.controllers.size(), 2u);
  EXPECT_EQ(s.controllers[1].name, "smlc");
  EXPECT_DOUBLE_EQ(s.controllers[1].smlc.sp_s, 1.5 / 60.0 / 25.0);
  EXPECT_DOUBLE_EQ(s.controllers[1].smlc.period_s, 1.0 / 60.0);  // default: 1/f0
  EXPECT_EQ(s.ticks(), 6667);  // ceil(4 x 5000/3): period 4 complete
}

TEST(Scenario, UnknownKeySuggestsTheClosestWithLineAndColumn) {
  const std::string text = kBase + "KLL = 1\n";
  // KLL after [controllers.smlc] lands in that table: line 13, column 1.
  EXPECT_EQ(problems(text),
            "t.toml:13:1: controllers.smlc.KLL = 1: unknown key (did you mean "
            "controllers.smlc.KL?)\n");
  EXPECT_EQ(problems(kBase, {"plant.f1=5000"}),
            "--set: plant.f1 = 5000: unknown key (did you mean plant.f1_hz?)\n");
  EXPECT_EQ(problems("sample_rate = 1000.0\n" + kBase.substr(kBase.find("duration"))),
            "t.toml:1:1: sample_rate = 1000.0: unknown key (did you mean sample_rate_hz?)\n");
  EXPECT_EQ(problems(kBase + "[plantt]\ntype = \"vcm\"\n"),
            "t.toml:13:2: plantt = {...}: unknown table (did you mean plant?)\n");
}

TEST(Scenario, LearningKeysOnABaselineAreNamed) {
  EXPECT_EQ(problems(kBase, {"controllers.pd.KL=0.1"}),
            "--set: controllers.pd.KL = 0.1: applies to learning controllers "
            "only (names starting with smlc); a baseline (pd*) takes K, Lambda, Gamma, "
            "u_limit_a\n");
  EXPECT_EQ(problems(kBase + "[controllers.lqr]\nK = 1.0\n"),
            "t.toml:13:14: controllers.lqr = {...}: controller names must start with pd (a "
            "baseline), smlc (a learning controller), rc or afc (the peers: "
            "docs/controllers.md), or the table must have type = \"lti\" (docs/controller.md)\n");
}

TEST(Scenario, WrongTypesAreErrors) {
  EXPECT_EQ(problems(kBase, {"controllers.smlc.N=25.5"}),
            "--set: controllers.smlc.N = 25.5: must be an integer (independent shape functions "
            "on the period (Eq. 14)\n");
  EXPECT_EQ(problems(kBase, {"sample_rate_hz=fast"}),
            "--set: sample_rate_hz = fast: must be a number (Hz) (controller sample rate "
            "fs)\n");
  EXPECT_EQ(problems(kBase, {"allow_undersampled_basis=1"}),
            "--set: allow_undersampled_basis = 1: must be a boolean (run a basis whose support "
            "d = 2T/N spans fewer than two samples (Eq. 14)\n");
}

TEST(Scenario, OutOfRangeAndNaNPrintTheValueAndTheRuleWithItsUnit) {
  EXPECT_EQ(problems(kBase, {"sample_rate_hz=-1.0"}),
            "--set: sample_rate_hz = -1.0: must be > 0 Hz (controller sample rate fs)\n");
  EXPECT_EQ(problems(kBase, {"disturbance.f0_hz=nan"}),
            "--set: disturbance.f0_hz = nan: must be > 0 Hz (fundamental of the input "
            "disturbance (Eq. 23's omega))\n");
  EXPECT_EQ(problems(kBase, {"sensor.delay_samples=64"}),
            "--set: sensor.delay_samples = 64: must be in [0, 63] samples (whole-sample "
            "measurement delay)\n");
  EXPECT_EQ(problems(kBase, {"plant.type=\"magnet\""}),
            "--set: plant.type = \"magnet\": must be one of vcm, ss, tf, file, ieej_v1 (vcm)\n");
  EXPECT_EQ(problems(kBase, {"controllers.smlc.KL=-1"}),
            "--set: controllers.smlc.KL = -1: must be a finite number >= 0 A/um (K_L of Eq. "
            "(13), the learning gain)\n");
}

TEST(Scenario, EveryProblemIsReportedAtOnce) {
  const auto r = load(kBase, {"sample_rate_hz=-1.0", "controllers.smlc.N=1", "KLL=2",
                              "disturbance.harmonic_orders=[1, 0]"});
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.problems.size(), 4u) << r.problems_text();
}

TEST(Scenario, MissingRequiredKeys) {
  EXPECT_EQ(problems("[controllers.smlc]\nK = 1e-5\nLambda = 100.0\n"),
            "t.toml:1:14: controllers.smlc.KL = (missing): required: the learning gain K_L of "
            "Eq. (13), A/um\n"
            "t.toml:1:14: controllers.smlc.N = (missing): required: the number of shape "
            "functions on the period (Eq. 14)\n");
  EXPECT_EQ(
      problems("seed = 3\n"),
      "t.toml: controllers = (missing): at least one controller is required: [controllers.pd] (a "
      "baseline: K, Lambda) and/or [controllers.smlc] (learning: K, Lambda, KL, N)\n");
}

TEST(Scenario, ShapeFunctionSpanningFewerThanTwoSamplesIsRefusedUnlessAllowed) {
  EXPECT_EQ(problems(kBase, {"controllers.smlc.N=4000"}),
            "--set: controllers.smlc.N = 4000: must be <= T/dt = 1666.6666666666665 so that the "
            "support d = 2T/N = 8.3333333333333337e-06 s of each shape function spans at least "
            "two samples of dt = 1.0000000000000001e-05 s (Eq. 14; the paper's Section 4) (set "
            "allow_undersampled_basis = true to run it anyway)\n");
  const auto r = load(kBase, {"controllers.smlc.N=4000", "allow_undersampled_basis=true"});
  ASSERT_TRUE(r.ok()) << r.problems_text();
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.problems[0].problem.severity, smlc::Problem::Severity::kWarning);
  EXPECT_NE(r.problems_text().find("warning: controllers.smlc.N = 4000"), std::string::npos);
}

TEST(Scenario, KernelSpanLongerThanThePeriod) {
  EXPECT_EQ(problems(kBase, {"controllers.smlc.sp_over_h=30.0"}),
            "t.toml:7:14: controllers.smlc.sp_s = 0.02: must be <= T = 0.016666666666666666 s "
            "(the kernel window of Fig. 4 spans at most one period)\n");
  EXPECT_EQ(problems(kBase, {"controllers.smlc.sp_s=0.001"}),
            "t.toml:12:1: controllers.smlc.sp_over_h = 1.5: give either sp_s (s) or sp_over_h "
            "(knot spacings h = T/N), not both\n");
}

TEST(Scenario, HarmonicAboveNyquist) {
  EXPECT_EQ(problems(kBase, {"sample_rate_hz=1000.0", "controllers.smlc.N=10",
                             "disturbance.harmonic_orders=[1, 2, 9]",
                             "disturbance.harmonic_amplitudes_a=[0.01, 0.005, 0.001]"}),
            "--set: disturbance.harmonic_orders = 9: harmonic 9 x f0 = 540 Hz must be below the "
            "Nyquist frequency sample_rate_hz / 2 = 500 Hz\n");
  EXPECT_EQ(problems(kBase, {"disturbance.harmonic_amplitudes_a=[0.01]"}),
            "--set: disturbance.harmonic_amplitudes_a = [0.01]: must have one amplitude (A) per "
            "entry of harmonic_orders (3)\n");
}

TEST(Scenario, DurationShorterThanOnePeriod) {
  EXPECT_EQ(problems(kBase, {"duration_periods=0.5"}),
            "--set: duration_periods = 0.5: must cover at least one disturbance period 1/f0 = "
            "0.016666666666666666 s (0.5 periods given)\n");
  EXPECT_EQ(problems(kBase, {"duration_s=0.01"}),
            "t.toml:3:1: duration_periods = 4: give either duration_s (s) or duration_periods "
            "(periods of 1/f0), not both\n"
            "--set: duration_s = 0.01: must cover at least one disturbance period 1/f0 = "
            "0.016666666666666666 s (0.59999999999999998 periods given)\n");
  const auto r = load(kBase, {"duration_periods=2"});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.problems_text(),
            "--set: warning: duration_periods = 2: covers 2 periods: the steady-state metrics "
            "need at least 3 periods and will be null\n");
}

TEST(Scenario, UnstableClosedLoopWithItsMargins) {
  const std::string text = problems(kBase, {"controllers.pd.K=3e-3"}, true);
  // The gains as written (K from --set, Lambda from the file).
  EXPECT_EQ(text.rfind("t.toml:4:14: controllers.pd = K = 3e-3, Lambda = 1466.08, "
                       "Gamma = 0: the closed loop of this controller's feedback part on the "
                       "plant is unstable (gain margin ",
                       0),
            0u)
      << text;
  EXPECT_NE(text.find("dB at "), std::string::npos);
  EXPECT_NE(text.find("lower K or Lambda"), std::string::npos);
}

TEST(Scenario, FilesThatDoNotExistOrDoNotParse) {
  const auto missing = sc::load_scenario("/nonexistent/s.toml");
  EXPECT_EQ(missing.problems_text(), "/nonexistent/s.toml: no such file\n");
  EXPECT_EQ(problems("seed = 1\n[plant\ntype = 1\n"),
            "t.toml:2:7: cannot be parsed as TOML: Error while parsing table header: expected "
            "']', saw '\\n'\n");
  EXPECT_EQ(problems(kBase, {"plant.type=file", "plant.file=\"no/such/plant.toml\""}),
            "--set: plant.file = \"" SMLC_SOURCE_DIR
            "/no/such/plant.toml\": cannot be read: " SMLC_SOURCE_DIR
            "/no/such/plant.toml: no such file\n");
}

TEST(Scenario, InlinePlantsAndKeysOfAnotherPlantType) {
  // A rigid body k/s^2 as a transfer function, discretised by ZOH at fs.
  const auto r =
      load(kBase, {"plant.type=tf", "plant.num=[1.3e8]", "plant.den=[1.0, 0.0, 0.0]"}, true);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  EXPECT_EQ(sc::discrete_plant(*r.scenario).nstates(), 2);
  EXPECT_EQ(
      problems(kBase, {"plant.type=ss", "plant.f1_hz=5000.0", "plant.A=[[0.0]]", "plant.B=[[1.0]]",
                       "plant.C=[[1.0]]"}),
      "--set: plant.f1_hz = 5000.0: applies only to plant.type = vcm (plant.type is \"ss\")\n");
  EXPECT_EQ(problems(kBase, {"plant.type=ss"}),
            "t.toml: plant.A = (missing): required with plant.type = \"ss\" (a matrix)\n"
            "t.toml: plant.B = (missing): required with plant.type = \"ss\" (a matrix)\n"
            "t.toml: plant.C = (missing): required with plant.type = \"ss\" (a matrix)\n");
  EXPECT_EQ(problems(kBase, {"plant.type=ss", "plant.A=[[0.0, 1.0], [0.0, 0.0]]",
                             "plant.B=[[0.0], [1.0]]", "plant.C=[[1.0, 0.0]]", "plant.D=[[0.5]]"}),
            "--set: plant.D = 0.5: must be 0: the simulator measures q[k] before u[k] is applied "
            "(strictly proper plant; DESIGN.md section 4)\n");
}

TEST(Scenario, SetOverridesFileOverridesDefaults) {
  const auto r = load(kBase + "[sensor]\nnoise_std_um = 0.5\n",
                      {"sensor.noise_std_um=0.25", "controllers.smlc.lead_samples=15"});
  ASSERT_TRUE(r.ok()) << r.problems_text();
  EXPECT_EQ(r.scenario->sensor.noise_std_um, 0.25);             // --set over the file
  EXPECT_EQ(r.scenario->controllers[1].smlc.lead_samples, 15);  // --set over the default 0
  EXPECT_EQ(r.scenario->disturbance.f0_hz, 60.0);               // default
  EXPECT_EQ(r.scenario->controllers[0].pid.K, 3.2031e-5);       // file
}

TEST(Scenario, ResolvedConfigurationReloadsToTheSameConfiguration) {
  const auto r = load(kBase, {"sensor.noise_std_um=0.1", "controllers.smlc.lead_samples=3"});
  ASSERT_TRUE(r.ok());
  const std::string json = sc::to_json(*r.scenario);
  const std::string toml = sc::to_toml(*r.scenario);
  sc::LoadOptions o;
  o.check_closed_loop = false;
  const auto from_json = sc::load_scenario_text(json, "r.json", ".", o, true);
  const auto from_toml = sc::load_scenario_text(toml, "r.toml", ".", o, false);
  ASSERT_TRUE(from_json.ok()) << from_json.problems_text();
  ASSERT_TRUE(from_toml.ok()) << from_toml.problems_text();
  EXPECT_EQ(sc::to_json(*from_json.scenario), json);
  EXPECT_EQ(sc::to_json(*from_toml.scenario), json);
}

TEST(Scenario, EveryKeyOfTheTableIsInDocs) {
  const std::string docs =
      smlc::io::read_text_file(std::filesystem::path(SMLC_SOURCE_DIR) / "docs/scenario.md");
  // docs/scenario.md embeds the generated table verbatim: regenerate with
  // `smlc validate --keys` when the table changes.
  EXPECT_NE(docs.find(sc::key_table_markdown()), std::string::npos)
      << "docs/scenario.md is out of date; the table is:\n"
      << sc::key_table_markdown();
}

TEST(Scenario, SuggestionsUseEditDistance) {
  EXPECT_EQ(sc::edit_distance("KLL", "KL"), 1);
  EXPECT_EQ(sc::edit_distance("kitten", "sitting"), 3);
  EXPECT_EQ(sc::suggest_key("controllers.smlc_paper.Lamda"), "controllers.smlc_paper.Lambda");
  EXPECT_EQ(sc::suggest_key("zzzzzzzzzz"), "");
}

}  // namespace
