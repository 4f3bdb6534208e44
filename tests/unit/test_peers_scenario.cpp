// The peers as scenario controllers (issue 14): rc* and afc* plug-ins on an lti baseline,
// loaded (keys validated with the key named), tuned by their own analysis, run, rerun from the
// resolved configuration, refused by the batched engine; and smlc compare on a small loop.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "period_bin.hpp"
#include "smlc/analysis/convergence.hpp"
#include "smlc/control/problem.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/compare.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace sc = smlc::scenario;
namespace {

// scenarios/compare/vcm_1khz.toml's loop, noise-free, 30 periods of 10 Hz.
const std::string kLoop = R"(name = "peers"
sample_rate_hz = 1000.0
duration_periods = 30
[disturbance]
f0_hz = 10.0
bias_a = 0.001
harmonic_orders = [1, 2, 4]
harmonic_amplitudes_a = [0.01, 0.005, 0.0025]
[record]
signals = ["e", "u", "w"]
[controllers.base]
type = "lti"
design = "tf"
num = [0.0026700598999999997, -0.002417]
den = [1.0, 0.0]
dt_s = 0.001
)";

const std::string kPeers = R"(
[controllers.rc]
feedback = "base"
[controllers.afc]
feedback = "base"
)";

sc::LoadResult load(const std::string& text, std::vector<std::string> sets = {}) {
  sc::LoadOptions o;
  o.overrides = std::move(sets);
  return sc::load_scenario_text(text, "peers.toml", ".", o);
}

const sc::ControllerConfig& named(const sc::Scenario& s, const std::string& n) {
  for (const auto& c : s.controllers) {
    if (c.name == n) return c;
  }
  throw std::runtime_error("no controller " + n);
}

bool has_problem(const sc::LoadResult& r, const std::string& key, const std::string& words) {
  for (const auto& p : r.problems) {
    if (p.is_error() && p.problem.key == key && p.to_string().find(words) != std::string::npos) {
      return true;
    }
  }
  return false;
}

TEST(PeerScenario, TunedByTheirOwnAnalysisAndLearn) {
  const sc::LoadResult r = load(kLoop + kPeers);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::Scenario& s = *r.scenario;
  const auto& rc = named(s, "rc");
  EXPECT_EQ(rc.peer, "rc");
  EXPECT_GT(rc.rc.kr, 0);
  EXPECT_GE(rc.rc.lead_samples, 0);
  EXPECT_GE(rc.rc.q_half_order, 0);
  const auto& afc = named(s, "afc");
  ASSERT_EQ(afc.afc.count, 4);  // the bias and the harmonics 1, 2, 4
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(afc.afc.harmonics[static_cast<std::size_t>(i)].mu, 0);
    EXPECT_TRUE(std::isfinite(afc.afc.harmonics[static_cast<std::size_t>(i)].phase_rad));
  }
  sc::RunOptions ro;
  ro.analyze = false;
  ro.psd = false;
  const sc::RunOutput out = sc::run_scenario(s, ro);
  ASSERT_EQ(out.controllers.size(), 3u);
  const auto metric = [&](const std::string& n) {
    for (const auto& o : out.controllers) {
      if (o.name == n) {
        EXPECT_EQ(o.status, smlc::sim::RunStatus::kOk) << n;
        return o.metrics.steady_rms_um.value_or(1e300);
      }
    }
    return 1e300;
  };
  const double base = metric("base");
  // Tuned for 0.5 per period, 30 periods: the AFC cancels the disturbance's own harmonics
  // exactly, still decaying in the steady window (0.5^27 = 7e-9 of period 1; measured 8e-11 of
  // the baseline, bound 1e-8); the RC's
  // Q-filter (|Q| < 1 at the harmonics) leaves (1 - Q)/(1 - lambda) of each: below 2e-3 of the
  // baseline (measured 9.6e-4).
  EXPECT_LT(metric("afc"), 1e-8 * base);
  EXPECT_LT(metric("rc"), 2e-3 * base);
}

// P = z^-1 under C = 0.5 (the loop of Compare.RepetitiveWithExactPeriodAndQOneReachesMachine-
// Precision below), Eq. (23) at 10 Hz, noise-free: the RC's rates are clean there (no slow loop
// dynamics); on the VCM loop the transient's content between the harmonics, where |lambda| is
// nearer 1, leaks into the slowest harmonic's bin (its rate drifts from 0.69 to 0.89 with the
// window: section 2 of docs/controllers.md).
const std::string kDelayLoop = R"(name = "delay"
sample_rate_hz = 1000.0
duration_periods = 24
[plant]
type = "tf"
num = [1.0]
den = [1.0, 0.0]
dt_s = 0.001
[disturbance]
f0_hz = 10.0
[controllers.base]
type = "lti"
design = "gain"
k = 0.5
[controllers.rc]
feedback = "base"
)";

TEST(PeerScenario, SummaryFactorIsTheirOwnAnalysisAndMatchesTheSimulatedDecay) {
  // Each peer tuned for 0.5 per period: the AFC on the 1 kHz VCM loop above (the bias and
  // harmonics 1, 2, 4), the RC on the delay loop; 24 periods of n = 100 samples.
  for (const std::string& text : {kLoop + kPeers, kDelayLoop + "[record]\nsignals = [\"e\"]\n"}) {
    const sc::LoadResult r = load(text, {"duration_periods=24"});
    ASSERT_TRUE(r.ok()) << r.problems_text();
    const sc::Scenario& s = *r.scenario;
    sc::RunOptions ro;
    ro.psd = false;
    const sc::RunOutput out = sc::run_scenario(s, ro);
    const auto summary = nlohmann::json::parse(smlc::io::summary_json(out));
    const std::int64_t n = 100;
    for (std::size_t i = 0; i < s.controllers.size(); ++i) {
      const sc::ControllerConfig& c = s.controllers[i];
      if (!c.is_peer()) continue;
      SCOPED_TRACE(s.name + " " + c.name);
      const sc::PeerPrediction p = sc::predict_peer(s, c);
      ASSERT_TRUE(p.stable);
      const auto& m = summary["controllers"][c.name]["metrics"];
      ASSERT_TRUE(m["convergence_factor"].is_number());
      EXPECT_EQ(m["convergence_factor"].get<double>(), p.factor_per_period);
      EXPECT_EQ(m["convergence_factor_basis"].get<std::string>(), p.basis);
      // Each learned harmonic's simulated rate: its Fourier bin per period, b_j, tends to its
      // steady value geometrically (an RC's Q-filter leaves a nonzero one), so the change from
      // one period to the next, d_j = b_{j+1} - b_j, falls by the rate itself:
      // (|d_16| / |d_4|)^(1/12), periods 0-based, after the loop's start-up.
      const std::vector<double>& e = out.sim.controllers[i].trace.e_um;
      ASSERT_GE(e.size(), static_cast<std::size_t>(24 * n));
      const auto change = [&](int j, int h) {
        return std::abs(smlc::test::period_bin(e, n, j + 1, h) -
                        smlc::test::period_bin(e, n, j, h));
      };
      for (std::size_t k = 0; k < p.harmonic_hz.size(); ++k) {
        const int h = static_cast<int>(std::lround(p.harmonic_hz[k] / s.disturbance.f0_hz));
        const double rate = std::pow(change(16, h) / change(4, h), 1.0 / 12.0);
        std::printf("%s %s harmonic %d: predicted %.4f simulated %.4f\n", s.name.c_str(),
                    c.name.c_str(), h, p.harmonic_factor[k], rate);
        // Asserted: on the delay loop every harmonic (measured within 2.2 %); the AFC's
        // slowest, the summary's factor (1.9 %): a faster harmonic's bin also collects the
        // slower ones' decaying modes (not periodic while they decay), as the kernel test
        // says (test_afc.cpp; the bias read 0.37 against 0.20). The RC on the VCM loop: printed.
        const bool slowest = p.harmonic_factor[k] == p.factor_per_period;
        if (s.name == "delay" || (c.name == "afc" && slowest)) {
          EXPECT_NEAR(rate / p.harmonic_factor[k], 1.0, 0.03) << "harmonic " << h;
        }
      }
    }
  }
}

TEST(PeerScenario, ResolvedConfigurationRerunsToTheSameBytes) {
  const sc::LoadResult r = load(kLoop + kPeers);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const std::string json = sc::to_json(*r.scenario);
  const sc::LoadResult again = sc::load_scenario_text(json, "summary.json", ".", {}, true);
  ASSERT_TRUE(again.ok()) << again.problems_text();
  EXPECT_EQ(sc::to_json(*again.scenario), json);
  const sc::LoadResult toml = load(sc::to_toml(*r.scenario));
  ASSERT_TRUE(toml.ok()) << toml.problems_text();
  EXPECT_EQ(sc::to_json(*toml.scenario), json);
}

TEST(PeerScenario, KeysAreValidatedWithTheKeyNamed) {
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.rc]\nkr = 0.1\n"), "controllers.rc.feedback",
                          "required"));
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.rc]\nfeedback = \"nope\"\n"),
                          "controllers.rc.feedback", "lti controller"));
  EXPECT_TRUE(has_problem(
      load(kLoop + "[controllers.rc]\nfeedback = \"base\"\nq_half_order = 4\nq_cutoff_hz = 600\n"),
      "controllers.rc.q_cutoff_hz", "below the Nyquist frequency"));
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.rc]\nfeedback = \"base\"\nq_half_order = 4\n"),
                          "controllers.rc.q_half_order", "q_cutoff_hz"));
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.rc]\nfeedback = \"base\"\nkr = -1\n"),
                          "controllers.rc.kr", "> 0"));
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.rc]\nfeedback = \"base\"\nKL = 1\n"),
                          "controllers.rc.KL", "unknown key"));
  EXPECT_TRUE(has_problem(
      load(kLoop + "[controllers.afc]\nfeedback = \"base\"\nharmonics = [1, 2]\nmu = [0.1]\n"),
      "controllers.afc.mu", "one value per harmonic"));
  EXPECT_TRUE(
      has_problem(load(kLoop + "[controllers.afc]\nfeedback = \"base\"\nharmonics = [1, 1]\n"),
                  "controllers.afc.harmonics", "twice"));
  EXPECT_TRUE(
      has_problem(load(kLoop + "[controllers.afc]\nfeedback = \"base\"\nharmonics = [60]\n"),
                  "controllers.afc.harmonics", "Nyquist"));
  // The block's own rules (find_problems) at the scenario's keys, gains left to tune included:
  // the lead tuned counts 0 in the reach, N = 4 < m + k + 1 = 5.
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.rc]\nfeedback = \"base\"\nperiod_s = "
                                       "0.004\nq_half_order = 4\nq_cutoff_hz = 100\n"),
                          "controllers.rc.period_s", "q_half_order + lead_samples + 1"));
  EXPECT_TRUE(has_problem(load(kLoop + "[controllers.afc]\nfeedback = \"base\"\nharmonics = "
                                       "[1, 2]\nphase_rad = [0.5, nan]\n"),
                          "controllers.afc.phase_rad", "finite"));
  std::string many = "[controllers.afc]\nfeedback = \"base\"\nperiod_s = 1.0\nharmonics = [1";
  for (int h = 2; h <= 33; ++h) many += ", " + std::to_string(h);
  EXPECT_TRUE(has_problem(load(kLoop + many + "]\n"), "controllers.afc.harmonics",
                          "holds 33 harmonics: must hold 1..32"));
  // A learning gain far too large: the check names the controller and the instability.
  EXPECT_TRUE(has_problem(
      load(kLoop +
           "[controllers.rc]\nfeedback = \"base\"\nkr = 1e3\nlead_samples = 0\nq_half_order = 0\n"),
      "controllers.rc", "unstable"));
}

TEST(PeerScenario, SweepsRunThemOnTheSingleSimulator) {
  const sc::LoadResult r = load(kLoop + kPeers);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  sc::Scenario s = *r.scenario;
  const std::string why = sc::batch_refusal(s, sc::simulation_spec(s));
  EXPECT_NE(why.find("controllers.afc"), std::string::npos) << why;
  // run_scenarios (the sweep's runner) gives the peers' predicted factor as run_scenario does.
  const sc::ManyOutput many = sc::run_scenarios({s}, {});
  ASSERT_TRUE(many.outcomes[0]);
  for (const auto& o : *many.outcomes[0]) {
    if (o.name != "rc" && o.name != "afc") continue;
    ASSERT_TRUE(o.peer_factor) << o.name;
    EXPECT_EQ(*o.peer_factor, sc::predict_peer(s, named(s, o.name)).factor_per_period) << o.name;
  }
}

TEST(Compare, TableOnASmallLoopHasTheColumnsAndSaneNumbers) {
  // With sensor and input noise (for the waterbed), 24 periods.
  const sc::LoadResult r = load(
      kLoop + kPeers + R"(
[controllers.smlc]
feedback = "base"
learn_from = "feedback"
KL = 245.0
N = 10
sp_over_h = 1.5
)",
      {"duration_periods=24", "disturbance.input_noise_std_a=0.0002", "sensor.noise_std_um=0.002"});
  ASSERT_TRUE(r.ok()) << r.problems_text();
  sc::CompareOptions o;
  o.timing = false;
  const sc::CompareResult c = sc::compare(*r.scenario, o);
  ASSERT_EQ(c.rows.size(), 4u);
  EXPECT_EQ(c.rows[0].name, "base");
  EXPECT_EQ(c.rows[0].kind, "baseline");
  const std::string csv = sc::compare_csv(c);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "controller,kind,status,periods_to_10pct,periods_to_1pct,residual_rms_um,"
            "steady_rms_um,rpe_pp_um,nrpe_3sigma_um,s_ratio_max,s_ratio_mean,mismatch_0.1pct,"
            "mismatch_1pct,mismatch_5pct,perturbed,state_bytes");
  const double base_rpe = *c.rows[0].rpe_pp_um;
  for (std::size_t i = 1; i < c.rows.size(); ++i) {
    const sc::CompareRow& x = c.rows[i];
    SCOPED_TRACE(x.name);
    EXPECT_EQ(x.status, "ok");
    ASSERT_TRUE(x.rpe_pp_um);
    EXPECT_LT(*x.rpe_pp_um, 0.5 * base_rpe);  // every learning controller lowers the RPE
    ASSERT_TRUE(x.periods_to_10pct);
    EXPECT_GE(*x.periods_to_10pct, 1);
    ASSERT_TRUE(x.s_ratio_max && x.s_ratio_mean);
    EXPECT_GT(*x.s_ratio_mean, 0);
    EXPECT_GT(x.state_bytes, 0u);
    ASSERT_EQ(x.mismatch.size(), 3u);
  }
  // The baseline against itself.
  EXPECT_DOUBLE_EQ(*c.rows[0].s_ratio_max, 1.0);
  // Bytes: deterministic (no timing in the CSV; the JSON's timing block apart).
  const sc::CompareResult again = sc::compare(*r.scenario, o);
  EXPECT_EQ(sc::compare_csv(again), csv);
  auto strip = [](const std::string& j) {
    nlohmann::ordered_json t = nlohmann::ordered_json::parse(j);
    t.erase("timing_machine_dependent");
    return t.dump();
  };
  EXPECT_EQ(strip(sc::compare_json(again)), strip(sc::compare_json(c)));
}

TEST(Compare, RepetitiveWithExactPeriodAndQOneReachesMachinePrecision) {
  // kDelayLoop: P = z^-1 under C = 0.5 (T = 0.5 z^-1 / (1 + 0.5 z^-1) from w to -e, |z T| in
  // [2/3, 2] with phase within 30 deg: Q = 1 admissible), Eq. (23) at 10 Hz, N = 100.
  const sc::LoadResult r = load(kDelayLoop + "q_half_order = 0\n", {"duration_periods=60"});
  ASSERT_TRUE(r.ok()) << r.problems_text();
  EXPECT_EQ(named(*r.scenario, "rc").rc.q_half_order, 0);
  sc::CompareOptions o;
  o.timing = false;
  o.mismatch = {};
  const sc::CompareResult c = sc::compare(*r.scenario, o);
  ASSERT_EQ(c.rows.size(), 2u);
  const sc::CompareRow& rc = c.rows[1];
  ASSERT_TRUE(rc.residual_rms_um && rc.periods_to_1pct);
  const double first = c.period_rms_um[1].front();
  // Machine precision: the kernel test's rounding floor is 1.8e-13 of period 1 (test_repetitive).
  EXPECT_LT(*rc.residual_rms_um, 1e-12 * first);
  EXPECT_LE(*rc.periods_to_1pct, 12);  // tuned for 0.5 per period: 1 % in about 7
}

// smlc* with target_factor: K_L tuned by the SMLC's own analysis (resolve_smlc_gain), on the
// 1 kHz VCM comparison loop, whose SMLC (N = 10, K_L = 245 by hand) is predicted at 0.514.
double smlc_factor(const sc::Scenario& s, double kl) {
  sc::ControllerConfig c = named(s, "smlc");
  c.smlc.KL = kl;
  const auto r = smlc::analysis::analyze_convergence(sc::convergence_inputs(s, c));
  return r.verdict == smlc::analysis::Verdict::kConverges ? r.exact.factor_per_period
                                                          : std::numeric_limits<double>::infinity();
}

sc::LoadResult load_with(const std::string& file, std::vector<std::string> sets) {
  sc::LoadOptions o;
  o.overrides = std::move(sets);
  return sc::load_scenario(std::string(SMLC_SOURCE_DIR) + "/scenarios/" + file, o);
}
sc::LoadResult load_vcm_1khz(std::vector<std::string> sets) {
  return load_with("compare/vcm_1khz.toml", std::move(sets));
}

// The load is refused with a problem at controllers.smlc.target_factor that says `why`.
void expect_refused_at_target_factor(const sc::LoadResult& r, const std::string& why) {
  EXPECT_FALSE(r.ok());
  EXPECT_TRUE(has_problem(r, "controllers.smlc.target_factor", why)) << r.problems_text();
}

TEST(SmlcTuning, TheWalkOnTheGridStopsAtTheFirstKlThatMeetsTheTarget) {
  // The factor against K_L on this loop (smlc analyze): 0.97 at 30, 0.72 at 180, 0.51 at 245,
  // 0.38 at 300, 0.61 at 490, divergent from about 980: a sharp minimum.
  const double r2 = std::sqrt(2.0);
  struct Start {
    double kl;
    double before;  // the grid neighbour the walk came from, which does not meet the target
  };
  for (const Start st : {Start{245.0, 1 / r2}, Start{40.0, 1 / r2}, Start{5000.0, r2}}) {
    const sc::LoadResult r = load_vcm_1khz(
        {"controllers.smlc.KL=" + std::to_string(st.kl), "controllers.smlc.target_factor=0.5"});
    ASSERT_TRUE(r.ok()) << r.problems_text();
    for (const auto& p : r.problems) EXPECT_FALSE(p.is_error()) << p.to_string();
    const sc::ControllerConfig& c = named(*r.scenario, "smlc");
    EXPECT_TRUE(c.tune_kl);
    const double kl = c.smlc.KL;
    // On the grid start 2^(k/2) (rounding of the products: 1e-9).
    const double k = 2 * std::log2(kl / st.kl);
    EXPECT_NEAR(k, std::round(k), 1e-9) << "KL = " << kl;
    EXPECT_LE(smlc_factor(*r.scenario, kl), 0.5) << "start " << st.kl;
    EXPECT_GT(smlc_factor(*r.scenario, kl * st.before), 0.5) << "start " << st.kl;
  }
}

TEST(SmlcTuning, AnUnreachableTargetKeepsTheFastestAndWarns) {
  const sc::LoadResult r =
      load_vcm_1khz({"controllers.smlc.KL=245", "controllers.smlc.target_factor=0.01"});
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const double kl = named(*r.scenario, "smlc").smlc.KL;
  const double f = smlc_factor(*r.scenario, kl);
  EXPECT_GT(f, 0.01);
  // The walk stopped where the factor stopped falling, both ways on the grid.
  EXPECT_LT(f, smlc_factor(*r.scenario, kl * std::sqrt(2.0)));
  EXPECT_LT(f, smlc_factor(*r.scenario, kl / std::sqrt(2.0)));
  bool warned = false;
  for (const auto& p : r.problems) {
    warned = warned || (!p.is_error() && p.problem.key == "controllers.smlc.target_factor" &&
                        p.to_string().find("not reached") != std::string::npos);
  }
  EXPECT_TRUE(warned) << r.problems_text();
}

TEST(SmlcTuning, NeedsAPositiveKlToStartFrom) {
  // KL = 0 is no learning: its factor is the feedback's alone, and the grid 0 2^(k/2) is 0.
  expect_refused_at_target_factor(
      load_vcm_1khz({"controllers.smlc.KL=0", "controllers.smlc.target_factor=0.5"}),
      "must then be > 0");
}

TEST(SmlcTuning, IsOfferedUpToABasisOf400) {
  // Up to 25 analyses at load, each seconds long for a basis of thousands: refused at the key
  // (on the paper's 100 kHz loop: the 1 kHz loop's T/dt = 100 bounds N below the limit).
  expect_refused_at_target_factor(
      load_with("fig5.toml", {"controllers.smlc.N=401", "controllers.smlc.target_factor=0.9"}),
      "offered up to N = 400 (N = 401");
}

TEST(SmlcTuning, NoConvergentKlIsAnErrorAtTheKey) {
  // K_L = 1e6: 2^-6 of it, 15625, is still far above the divergence limit (about 1000), and
  // every K_L of the walk is analysed as diverging in every build. (Not 1e15: from about 1e12
  // up, the analysis's factor is rounding, 6e49 in the Release build and 3e-6, "converges",
  // in the sanitizer build at -O1; a known limit, in the issue's note.)
  expect_refused_at_target_factor(
      load_vcm_1khz({"controllers.smlc.KL=1e6", "controllers.smlc.target_factor=0.5"}),
      "no K_L tried");
}

}  // namespace
