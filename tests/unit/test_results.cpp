// Results contract end to end through a scenario: the PD's steady-state error against the
// discrete loop's transfer function per harmonic, reproducible bytes, the resolved configuration
// rerunning to the same bytes, divergence as a result.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "smlc/analysis/loop_response.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/run.hpp"

namespace sc = smlc::scenario;
namespace {

// A run without the convergence analysis and the spectra (RunOptions is built by field: it
// also holds the learned-state hooks).
smlc::scenario::RunOptions sim_only() {
  smlc::scenario::RunOptions o;
  o.analyze = false;
  o.psd = false;
  return o;
}

const std::string kScenario = R"(name = "pd_check"
sample_rate_hz = 100000.0
duration_periods = 30
[disturbance]
f0_hz = 60.0
bias_a = 0.001
harmonic_orders = [1, 2, 4]
harmonic_amplitudes_a = [0.01, 0.005, 0.0025]
harmonic_phases_rad = [0.3, 0.0, 1.0]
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

sc::Scenario load(const std::string& text, std::vector<std::string> sets = {}) {
  sc::LoadOptions o;
  o.overrides = std::move(sets);
  const auto r = sc::load_scenario_text(text, "t.toml", ".", o);
  if (!r.ok()) throw std::runtime_error(r.problems_text());
  return *r.scenario;
}

TEST(Results, PdSteadyStateErrorMatchesTheLoopTransferFunctionPerHarmonic) {
  const sc::Scenario s = load(kScenario);
  const sc::RunOutput run = sc::run_scenario(s, sim_only());
  const auto& pd = run.controllers[0];
  ASSERT_EQ(pd.name, "pd");
  // E(z) = Pd(z) / (1 + C(z) Pd(z)) D(z): the ZOH plant is exact for the held disturbance, so
  // the sampled steady state of each harmonic is |G(e^{j w dt})| times its amplitude.
  const smlc::StateSpace g =
      smlc::analysis::loop_system(sc::loop_plant(s), sc::linear_part(s.controllers[0]), 0,
                                  smlc::analysis::Response::kDisturbance);
  smlc::Vector f(4);
  f << 0.0, 60.0, 120.0, 240.0;
  const smlc::ComplexVector resp = smlc::frequency_response(g, f);
  const double amp[4] = {0.001, 0.01, 0.005, 0.0025};
  for (int i = 0; i < 4; ++i) {
    const double expected = std::abs(resp(i)) * amp[i];
    const double measured = pd.metrics.harmonics_um.at(f(i));
    // 1e-6 relative (the issue's bar): the transient has decayed by e^-600 after 27 periods and
    // the projection over whole 5000-sample windows does not leak; what remains is rounding.
    EXPECT_NEAR(measured, expected, 1e-6 * expected) << f(i) << " Hz";
  }
  // The summary's keys for these amplitudes.
  const auto j = nlohmann::json::parse(smlc::io::summary_json(run));
  const auto& h = j["controllers"]["pd"]["metrics"]["harmonics_um"];
  EXPECT_TRUE(h.contains("0") && h.contains("60") && h.contains("120") && h.contains("240"));
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["controllers"]["pd"]["status"], "ok");
  EXPECT_TRUE(j["controllers"]["pd"]["diverged_at_s"].is_null());
  EXPECT_EQ(j["controllers"]["smlc"]["metrics"]["period_rms_um"].size(), 30u);
  for (const char* key :
       {"period_rms_um", "steady_rms_um", "peak_to_peak_um", "harmonics_um", "periods_to_10pct",
        "periods_to_1pct", "u_rms_a", "u_peak_a", "convergence_factor", "phase_limit_hz"}) {
    EXPECT_TRUE(j["controllers"]["smlc"]["metrics"].contains(key)) << key;
  }
  for (const char* key : {"scenario", "smlc_version", "seed", "config"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
}

TEST(Results, SameSeedSameBytesOtherSeedOtherBytes) {
  const std::vector<std::string> noisy = {
      "sensor.noise_std_um=0.05", "disturbance.input_noise_std_a=0.001", "duration_periods=4"};
  const sc::Scenario s = load(kScenario, noisy);
  const sc::RunOutput a = sc::run_scenario(s);
  const sc::RunOutput b = sc::run_scenario(s);
  EXPECT_EQ(smlc::io::summary_json(a), smlc::io::summary_json(b));
  EXPECT_EQ(smlc::io::timeseries_csv(a), smlc::io::timeseries_csv(b));
  EXPECT_EQ(smlc::io::psd_csv(a), smlc::io::psd_csv(b));
  EXPECT_EQ(smlc::io::mat_bytes(a), smlc::io::mat_bytes(b));
  sc::Scenario other = s;
  other.seed = 2;
  EXPECT_NE(smlc::io::timeseries_csv(sc::run_scenario(other)), smlc::io::timeseries_csv(a));
}

TEST(Results, ResolvedConfigurationInSummaryRerunsToTheSameBytes) {
  const sc::Scenario s = load(kScenario, {"duration_periods=4", "sensor.noise_std_um=0.01",
                                          "controllers.smlc.lead_samples=2"});
  const sc::RunOutput first = sc::run_scenario(s);
  const std::string summary = smlc::io::summary_json(first);
  const auto again = sc::load_scenario_text(summary, "summary.json", ".", {}, true);
  ASSERT_TRUE(again.ok()) << again.problems_text();
  const sc::RunOutput second = sc::run_scenario(*again.scenario);
  EXPECT_EQ(smlc::io::summary_json(second), summary);
  EXPECT_EQ(smlc::io::timeseries_csv(second), smlc::io::timeseries_csv(first));
}

TEST(Results, ADivergingControllerStopsItsTraceAndTheOthersGoOn) {
  // N = 100 at 60 Hz and 100 kHz with a high learning gain diverges (DESIGN.md section 3).
  const sc::Scenario s = load(kScenario, {"controllers.smlc.N=100", "controllers.smlc.KL=2.0",
                                          "controllers.smlc.sp_over_h=0.0", "duration_periods=40"});
  const sc::RunOutput run = sc::run_scenario(s, sim_only());
  const auto& sm = run.controllers[1];
  ASSERT_EQ(sm.status, smlc::sim::RunStatus::kDiverged);
  ASSERT_TRUE(sm.diverged_at_s.has_value());
  EXPECT_FALSE(sm.metrics.steady_rms_um.has_value());
  EXPECT_EQ(run.controllers[0].status, smlc::sim::RunStatus::kOk);
  const std::string csv = smlc::io::timeseries_csv(run);
  // The last row: t, e_pd, u_pd, then empty cells for the diverged smlc (e, u, w).
  const std::string last = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
  EXPECT_EQ(last.substr(last.size() - 4), ",,,\n") << last;
  const auto j = nlohmann::json::parse(smlc::io::summary_json(run));
  EXPECT_EQ(j["controllers"]["smlc"]["status"], "diverged");
  EXPECT_TRUE(j["controllers"]["smlc"]["diverged_at_s"].is_number());
  EXPECT_TRUE(j["controllers"]["smlc"]["diverged_cause"] == "bound" ||
              j["controllers"]["smlc"]["diverged_cause"] == "non_finite");
}

TEST(Results, MatFileHasTheFixedHeader) {
  const sc::RunOutput run =
      sc::run_scenario(load(kScenario, {"duration_periods=3"}), sim_only());
  const std::string mat = smlc::io::mat_bytes(run);
  ASSERT_GT(mat.size(), 128u);
  const std::string header = smlc::io::mat_header_text();
  EXPECT_EQ(mat.substr(0, header.size()), header);
}

}  // namespace
