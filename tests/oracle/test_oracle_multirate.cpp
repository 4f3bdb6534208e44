// bode and margins of a multirate loop against SciPy (tests/oracle/multirate_oracle.py, run
// here): the IEEJ benchmark's baseline as a scenario (scenarios/ieej/ieej_case.toml: a PID at
// the PES rate Ts and four notches at Ts/2, the plant input held at Ts/2 with the exact 10 us
// delay). smlc lifts the loop broken at the sensor (scenario::lifted_open_loop); the oracle
// evaluates the frequency-domain formula over the aliases of the fast path, with its own
// expm-based discretisation of the plant. Fails (does not skip) without python3-scipy.
#include "oracle/oracle_common.hpp"
#include "smlc/plant/ieej.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

using namespace oracle;
namespace sc = smlc::scenario;

namespace {

json ask(const json& req) {
  const auto dir = exchange_dir("multirate");
  const auto in = dir / "request.json";
  const auto out = dir / "answer.json";
  std::ofstream(in) << req.dump();
  const std::string script = std::string(SMLC_SOURCE_DIR) + "/tests/oracle/multirate_oracle.py";
  const auto [rc, log] = run("/usr/bin/python3 " + script + " " + in.string() + " " + out.string());
  EXPECT_EQ(rc, 0) << "multirate oracle failed (install python3-scipy with scripts/setup.sh): "
                   << log;
  json a = rc == 0 ? read_json(out) : json::object();
  std::filesystem::remove_all(dir);
  return a;
}

std::vector<double> to_std(const Vector& v) { return {v.data(), v.data() + v.size()}; }

}  // namespace

TEST(OracleMultirate, PidAndFourNotchesAtHalfTsFrequencyResponseAndMargins) {
  const sc::LoadResult r =
      sc::load_scenario(std::string(SMLC_SOURCE_DIR) + "/scenarios/ieej/ieej_case.toml");
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::Scenario& s = *r.scenario;
  ASSERT_EQ(s.plant.substeps, 2);
  const sc::ControllerConfig* pid = nullptr;
  for (const auto& c : s.controllers) {
    if (c.name == "pid") pid = &c;
  }
  ASSERT_NE(pid, nullptr);
  ASSERT_EQ(pid->filters.size(), 4u);

  // The oracle's inputs: the continuous delay-free plant (in um, the scenario's unit), its
  // delay, the PID's z-domain coefficients at Ts, the notches' matrices at Ts/2.
  const StateSpace p = smlc::ieej::ieej_delay_free(smlc::ieej::ieej_case(s.plant.ieej_case));
  json req = {{"A", mat_json(p.A())},
              {"B", mat_json(p.B())},
              {"C", mat_json(p.C() * smlc::ieej::kTrackPitchUm)},
              {"delay_s", smlc::ieej::kDelayS},
              {"ts", 1.0 / s.sample_rate_hz},
              {"M", s.plant.substeps},
              {"num", to_std(pid->block.num)},
              {"den", to_std(pid->block.den)},
              {"margins", true}};
  json filters = json::array();
  for (const std::string& name : pid->filters) {
    for (const auto& b : s.blocks) {
      if (b.name != name) continue;
      EXPECT_EQ(b.rate_divisor, 2) << name;
      filters.push_back(
          {{"A", mat_json(b.a)}, {"B", mat_json(b.b)}, {"C", mat_json(b.c)}, {"D", mat_json(b.d)}});
    }
  }
  req["filters"] = filters;
  const std::vector<double> f = grid(1.0, 13150.0, 300);  // to just below the Nyquist 13.2 kHz
  req["freqs_hz"] = f;
  const json a = ask(req);
  ASSERT_TRUE(a.contains("re")) << a.dump();

  const StateSpace l = sc::scenario_response(s, "pid", smlc::analysis::Response::kLoop);
  const std::vector<std::complex<double>> ours = our_freqresp(l, f);
  const std::vector<double> re = a["re"].get<std::vector<double>>();
  const std::vector<double> im = a["im"].get<std::vector<double>>();
  ASSERT_EQ(re.size(), f.size());
  std::vector<std::complex<double>> theirs(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) theirs[i] = {re[i], im[i]};
  const double rel = max_rel_pointwise(ours, theirs);
  std::cout << "multirate loop vs SciPy: max relative difference " << rel << " over " << f.size()
            << " frequencies\n";
  // Two exact evaluations of one loop, by different routes (a lifted state space vs the fold of
  // the fast path's two aliases, each discretisation its own expm): rounding, amplified near
  // the lightly damped modes (zeta 0.001 at 5 kHz); measured 3.9e-12.
  EXPECT_LT(rel, 1e-10);

  const smlc::StabilityMargins m = smlc::stability_margins(l);
  const json& o = a["margins"];
  std::cout << "margins: crossover " << m.crossover_hz << " Hz (SciPy " << o["crossover_hz"]
            << "), PM " << m.phase_margin_deg << " deg at " << m.pm_freq_hz << " Hz (SciPy "
            << o["phase_margin_deg"] << " at " << o["pm_freq_hz"] << "), GM " << m.gain_margin_db
            << " dB at " << m.gm_freq_hz << " Hz (SciPy " << o["gain_margin_db"] << " at "
            << o["gm_freq_hz"] << ")\n";
  const std::vector<double> crossings = o["crossings_hz"].get<std::vector<double>>();
  ASSERT_EQ(m.crossings_hz.size(), crossings.size());
  // Every crossing refined to ~1e-12 Hz on both sides (bisection here, brentq there) of the
  // same response (equal to 1e-9 above): 1e-8 relative leaves room for the response's own
  // difference divided by the slope of |L| at the crossing.
  for (std::size_t i = 0; i < crossings.size(); ++i) {
    EXPECT_NEAR(m.crossings_hz[i], crossings[i], 1e-8 * crossings[i]) << i;
  }
  EXPECT_NEAR(m.crossover_hz, o["crossover_hz"].get<double>(), 1e-8 * m.crossover_hz);
  EXPECT_NEAR(m.phase_margin_deg, o["phase_margin_deg"].get<double>(), 1e-6);
  EXPECT_NEAR(m.pm_freq_hz, o["pm_freq_hz"].get<double>(), 1e-8 * m.pm_freq_hz);
  EXPECT_NEAR(m.gain_margin_db, o["gain_margin_db"].get<double>(), 1e-6);
  EXPECT_NEAR(m.gm_freq_hz, o["gm_freq_hz"].get<double>(), 1e-8 * m.gm_freq_hz);
}
