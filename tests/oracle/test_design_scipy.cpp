// The feedback-block designers (PID, notch, peak, lead-lag, low-pass) discretised by zoh,
// tustin (with and without prewarp) and matched, against SciPy (tests/oracle/design_oracle.py:
// the prototypes from their formulas, discretised by SciPy, the matched map written out with
// numpy; the pulse response by signal.dlsim). Compared: the discrete frequency response of our
// design (smlc::frequency_response of design::discretize) and the unit-pulse response of the kernel
// block that runs it (LtiBlock, the realisation the simulator uses). Fails (does not skip) without
// python3-scipy.
#include "oracle/oracle_common.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/lti/design.hpp"

using namespace oracle;

namespace {

struct DesignCase {
  std::string name, design;
  json params;
  double sample_time_s;
  std::string method;
  double prewarp_hz;
};

std::vector<DesignCase> design_cases() {
  const double ts = 1e-5;  // the paper's 100 kHz
  std::vector<DesignCase> c;
  const json pid = {{"kp", 2e-3}, {"ki", 3.0}, {"kd", 4e-7}, {"tf_s", 2e-5}};
  for (const char* m : {"zoh", "tustin", "matched"}) {
    c.push_back({std::string("pid_") + m, "pid", pid, ts, m, 0.0});
  }
  const json notch = {{"frequency_hz", 3000.0}, {"zeta_num", 0.02}, {"zeta_den", 0.3}};
  c.push_back({"notch_tustin_prewarp", "notch", notch, ts / 2, "tustin", 3000.0});
  c.push_back({"notch_tustin", "notch", notch, ts / 2, "tustin", 0.0});
  c.push_back({"notch_zoh", "notch", notch, ts / 2, "zoh", 0.0});
  c.push_back({"notch_matched", "notch", notch, ts / 2, "matched", 0.0});
  const json deep = {{"frequency_hz", 12000.0}, {"zeta_num", 0.0}, {"zeta_den", 0.1}};
  c.push_back({"notch_deep_tustin_prewarp", "notch", deep, ts / 2, "tustin", 12000.0});
  const json peak = {{"frequency_hz", 500.0}, {"zeta", 0.05}, {"gain", 10.0}};
  c.push_back({"peak_tustin_prewarp", "peak", peak, ts, "tustin", 500.0});
  c.push_back({"peak_zoh", "peak", peak, ts, "zoh", 0.0});
  const json ll = {{"zero_hz", 300.0}, {"pole_hz", 3000.0}, {"gain", 2.0}};
  c.push_back({"lead_lag_zoh", "lead_lag", ll, ts, "zoh", 0.0});
  c.push_back({"lead_lag_tustin", "lead_lag", ll, ts, "tustin", 0.0});
  c.push_back({"lead_lag_matched", "lead_lag", ll, ts, "matched", 0.0});
  c.push_back({"lowpass1_zoh",
               "lowpass",
               {{"cutoff_hz", 8000.0}, {"order", 1}, {"zeta", 0.0}},
               ts,
               "zoh",
               0.0});
  c.push_back({"lowpass2_matched",
               "lowpass",
               {{"cutoff_hz", 8000.0}, {"order", 2}, {"zeta", 0.6}},
               ts,
               "matched",
               0.0});
  c.push_back({"lowpass2_tustin",
               "lowpass",
               {{"cutoff_hz", 8000.0}, {"order", 2}, {"zeta", 0.6}},
               ts,
               "tustin",
               0.0});
  return c;
}

smlc::TransferFunction ours(const DesignCase& c) {
  namespace d = smlc::design;
  const json& p = c.params;
  smlc::TransferFunction g;
  if (c.design == "pid") {
    g = d::pid(p["kp"], p["ki"], p["kd"], p["tf_s"]);
  } else if (c.design == "notch") {
    g = d::notch(p["frequency_hz"], p["zeta_num"], p["zeta_den"]);
  } else if (c.design == "peak") {
    g = d::peak(p["frequency_hz"], p["zeta"], p["gain"]);
  } else if (c.design == "lead_lag") {
    g = d::lead_lag(p["zero_hz"], p["pole_hz"], p["gain"]);
  } else {
    g = d::lowpass(p["cutoff_hz"], p["order"].get<int>(), p["zeta"]);
  }
  return d::discretize(g, c.sample_time_s, smlc::parse_c2d_method(c.method), c.prewarp_hz);
}

constexpr int kImpulse = 200;

TEST(DesignScipy, DiscretisedDesignsMatchScipy) {
  const std::vector<DesignCase> cases = design_cases();
  json req;
  req["cases"] = json::array();
  for (const DesignCase& c : cases) {
    const double nyq = 0.5 / c.sample_time_s;
    req["cases"].push_back({{"name", c.name},
                            {"design", c.design},
                            {"params", c.params},
                            {"sample_time_s", c.sample_time_s},
                            {"method", c.method},
                            {"prewarp_hz", c.prewarp_hz},
                            {"freqs_hz", grid(1.0, 0.999 * nyq, 300)},
                            {"nimpulse", kImpulse}});
  }
  const auto dir = exchange_dir("design");
  std::ofstream(dir / "request.json") << req.dump();
  const std::string script = std::string(SMLC_SOURCE_DIR) + "/tests/oracle/design_oracle.py";
  const auto [rc, log] = run("/usr/bin/python3 " + script + " " + (dir / "request.json").string() +
                             " " + (dir / "answer.json").string());
  ASSERT_EQ(rc, 0) << "design oracle failed (install python3-scipy with scripts/setup.sh): " << log;
  const json answer = read_json(dir / "answer.json");
  std::filesystem::remove_all(dir);
  for (const DesignCase& c : cases) {
    SCOPED_TRACE(c.name);
    const smlc::TransferFunction g = ours(c);
    const std::vector<double> f = req["cases"][&c - cases.data()]["freqs_hz"];
    const smlc::ComplexVector h =
        smlc::frequency_response(g, Eigen::Map<const Vector>(f.data(), Eigen::Index(f.size())));
    const std::vector<std::complex<double>> mine(h.data(), h.data() + h.size());
    const double rel = max_rel_pointwise(mine, complex_of(answer.at(c.name), "h"));
    report("scipy", "design/freq", c.name, rel);
    // Both sides evaluate second-order polynomials in z with poles within ~0.02 of the unit
    // circle (the notch at 100 kHz): coefficient rounding (1e-16) is amplified by 1/|z - p|^2
    // ~ 1e3..1e4 near the centre frequency; a tustin low-pass has a double zero at Nyquist,
    // where the grid's last point (0.999 Nyquist) has |H| ~ 1e-6 of its DC value, so its
    // relative error is ~1e6 times the coefficients' rounding (4e-10 measured). 1e-9 holds
    // every case with that margin or more.
    EXPECT_LE(rel, 1e-9);
    // The kernel block's unit-pulse response (its realisation of the same design).
    const smlc::StateSpace s = smlc::ss(g);
    smlc::LtiBlock<double> block;
    ASSERT_EQ(block.init(s.A(), s.B(), s.C(), s.D()), smlc::InitStatus::kOk);
    std::vector<double> y;
    for (int k = 0; k < kImpulse; ++k) y.push_back(block.step(k == 0 ? 1.0 : 0.0));
    const double rel_t =
        max_rel_peak(y, answer.at(c.name).at("impulse").get<std::vector<double>>(), y.size());
    report("scipy", "design/pulse", c.name, rel_t);
    // A recursion of 200 steps with poles of modulus up to 0.99: rounding grows with the
    // number of steps times the pole's transient gain, ~200 x 1e-16 x 1e2; 1e-10 has margin.
    EXPECT_LE(rel_t, 1e-10);
  }
}

}  // namespace
