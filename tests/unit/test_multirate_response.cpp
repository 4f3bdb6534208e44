// bode and margins on a multirate loop (issue 12 item 2; docs/lti.md "Multirate loops"): the
// open loop L(z) at the PES rate Ts of the loop broken at the sensor sample, lifted exactly
// (scenario::lifted_open_loop: the PID at Ts, its notches at Ts/2, the plant input held at
// Ts/2, the plant discretised at Ts/2 with its exact fractional delay), against the simulated
// multirate closed loop driven by sines at the sensor; against the IEEJ benchmark's own
// hand-derived Ts equivalent of its baseline; and the CLI's margins and bode of that loop.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <string>
#include <vector>

#include "smlc/benchmark/ieej.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/ieej.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace sa = smlc::analysis;
namespace sc = smlc::scenario;
using cplx = std::complex<double>;

namespace {

// The VCM under the example's PID at 26.4 kHz (7200 rpm x 220 sectors), two notches at
// 52.8 kHz, the plant input at 52.8 kHz with the 88 us delay exact (vcm_pid_notch_smlc.toml's
// baseline); sines at the sensor: runout harmonics of the 120 Hz rotation from 240 Hz to
// 12.6 kHz (below the PES Nyquist 13.2 kHz), one per bin of a whole-revolution DFT.
const std::vector<int> kOrders = {2, 5, 8, 12, 15, 20, 25, 35, 42, 50, 60, 80, 105};

std::string loop_text(const std::string& notch_rate_hz, int substeps) {
  std::string orders, amps;
  for (std::size_t i = 0; i < kOrders.size(); ++i) {
    orders += (i ? ", " : "") + std::to_string(kOrders[i]);
    amps += (i ? ", " : "") + std::string("0.01");
  }
  return R"(name = "mr"
sample_rate_hz = 26400.0
duration_periods = 60
[plant]
type = "vcm"
delay_model = "exact"
substeps = )" +
         std::to_string(substeps) +
         R"(
[disturbance]
f0_hz = 120.0
bias_a = 0.0
harmonic_orders = [1]
harmonic_amplitudes_a = [0.0]
[runout]
harmonic_orders = [)" +
         orders + R"(]
harmonic_amplitudes_um = [)" +
         amps + R"(]
[record]
signals = ["e", "y"]
[controllers.pid]
type = "lti"
design = "pid"
kp = 0.0496
ki = 15.0
kd = 3.383e-5
tf_s = 1.6e-5
filters = ["notch1", "notch2"]
[blocks.notch1]
design = "notch"
frequency_hz = 5200.0
zeta_num = 0.02
zeta_den = 0.3
rate_hz = )" +
         notch_rate_hz +
         R"(
[blocks.notch2]
design = "notch"
frequency_hz = 6100.0
zeta_num = 0.01
zeta_den = 0.3
rate_hz = )" +
         notch_rate_hz + "\n";
}

sc::Scenario load(const std::string& text) {
  const sc::LoadResult r = sc::load_scenario_text(text, "mr.toml", ".");
  EXPECT_TRUE(r.ok()) << r.problems_text();
  return *r.scenario;
}

// The DFT bin of x over its last `n` samples at `cycles` cycles per n samples.
cplx bin(const std::vector<double>& x, std::size_t n, int cycles) {
  cplx acc = 0;
  const std::size_t start = x.size() - n;
  for (std::size_t k = 0; k < n; ++k) {
    acc += x[start + k] * std::polar(1.0, -2 * std::numbers::pi * cycles * static_cast<double>(k) /
                                              static_cast<double>(n));
  }
  return acc;
}

smlc::Vector frequencies() {
  smlc::Vector f(static_cast<Eigen::Index>(kOrders.size()));
  for (std::size_t i = 0; i < kOrders.size(); ++i)
    f(static_cast<Eigen::Index>(i)) = 120.0 * kOrders[i];
  return f;
}

}  // namespace

// The simulated multirate loop with runout r at the sensor: the true error e = q = -T r and the
// controller's reading y = q + r = S r, so -E/Y = T/S = L at each runout frequency, whatever
// the runout's phases. The lifted L(z) gives it; the single-rate design of the same loop (the
// notches and the plant's hold at Ts) does not.
TEST(MultirateResponse, LiftedOpenLoopMatchesTheSimulatedSineResponseAtTheSensor) {
  const sc::Scenario s = load(loop_text("52800.0", 2));
  const smlc::StateSpace l = sc::scenario_response(s, "pid", sa::Response::kLoop);
  EXPECT_DOUBLE_EQ(l.dt(), 1.0 / 26400.0);
  const smlc::Vector f = frequencies();
  const smlc::ComplexVector lifted = smlc::frequency_response(l, f);
  const sc::Scenario naive_s = load(loop_text("26400.0", 1));
  const smlc::ComplexVector naive =
      smlc::frequency_response(sc::scenario_response(naive_s, "pid", sa::Response::kLoop), f);

  sc::RunOptions ro;
  ro.analyze = false;
  ro.psd = false;
  const sc::RunOutput run = sc::run_scenario(s, ro);
  const smlc::sim::Trace& t = run.sim.controllers[0].trace;
  ASSERT_EQ(t.e_um.size(), 60u * 220u);
  const std::size_t n = 20 * 220;  // the last 20 revolutions: every harmonic on a bin
  double worst = 0, naive_worst = 0;
  for (std::size_t i = 0; i < kOrders.size(); ++i) {
    const int cycles = 20 * kOrders[i];
    const cplx measured = -bin(t.e_um, n, cycles) / bin(t.y_um, n, cycles);
    const cplx predicted = lifted(static_cast<Eigen::Index>(i));
    const double rel = std::abs(measured - predicted) / std::abs(predicted);
    worst = std::max(worst, rel);
    naive_worst = std::max(
        naive_worst, std::abs(naive(static_cast<Eigen::Index>(i)) - measured) / std::abs(measured));
    // The slowest closed-loop pole (the PID's integral zero, ~50 Hz) decays by e^-60 or more
    // over the 40 revolutions before the window, so what is left is rounding: the ratio of two
    // DFTs of 4400 samples, worst where |L| is small (measured 4.4e-13 at worst).
    EXPECT_LT(rel, 1e-10) << f(static_cast<Eigen::Index>(i)) << " Hz: simulated " << measured
                          << ", lifted " << predicted;
  }
  std::cout << "lifted vs simulated: worst relative error " << worst
            << "; single-rate design: " << naive_worst << "\n";
  // The single-rate equivalent (notches and hold at Ts) is a different loop: the test can tell.
  EXPECT_GT(naive_worst, 1e-2);
}

// The disturbance response: a force held over Ts at the plant input to the error, lifted; against
// the simulated amplitude at each harmonic (the simulator holds d[k] over the M substeps).
TEST(MultirateResponse, LiftedDisturbanceResponseMatchesTheSimulatedAmplitude) {
  std::string text = loop_text("52800.0", 2);
  const auto cut = text.find("[runout]");
  text = text.substr(0, cut) + text.substr(text.find("[record]"));
  const auto d = text.find("harmonic_orders = [1]\nharmonic_amplitudes_a = [0.0]");
  text.replace(d, std::string("harmonic_orders = [1]\nharmonic_amplitudes_a = [0.0]").size(),
               "harmonic_orders = [3, 25, 60]\nharmonic_amplitudes_a = [0.01, 0.01, 0.01]");
  const sc::Scenario s = load(text);
  const smlc::StateSpace g = sc::scenario_response(s, "pid", sa::Response::kDisturbance);
  sc::RunOptions ro;
  ro.psd = false;
  ro.analyze = false;
  const sc::RunOutput run = sc::run_scenario(s, ro);
  double worst = 0;
  for (int h : {3, 25, 60}) {
    smlc::Vector f(1);
    f << 120.0 * h;
    const double predicted = 0.01 * std::abs(smlc::frequency_response(g, f)(0));
    const double simulated = run.controllers[0].metrics.harmonics_um.at(120.0 * h);
    worst = std::max(worst, std::abs(simulated - predicted) / predicted);
    // As above: the transient is gone (e^-60), what is left is rounding.
    EXPECT_NEAR(simulated, predicted, 1e-10 * predicted) << h;
  }
  std::cout << "disturbance response vs simulated amplitude: worst relative error " << worst
            << "\n";
}

// The IEEJ benchmark's baseline (scenarios/ieej/ieej_case.toml: PID at Ts, four notches at
// Ts/2, the plant at Ts/2 with the exact 10 us delay): the general lifting gives the loop the
// benchmark derives by hand for its own structure (ieej::baseline_loop: (A^2, (A + I) B) of
// the Ts/2 chain), and the same margins as the benchmark's own search.
TEST(MultirateResponse, IeejBaselineLoopEqualsTheBenchmarksTsEquivalent) {
  const sc::LoadResult r =
      sc::load_scenario(std::string(SMLC_SOURCE_DIR) + "/scenarios/ieej/ieej_case.toml");
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const smlc::StateSpace l = sc::scenario_response(*r.scenario, "pid", sa::Response::kLoop);
  const smlc::ieej::IeejModel m = smlc::ieej::ieej_case(1);
  const smlc::StateSpace ref = smlc::ieej::baseline_loop(m);  // A per track -> tracks
  const smlc::Vector f = smlc::logspace_hz(1.0, 13100.0, 400);
  const smlc::ComplexVector a = smlc::frequency_response(l, f);
  const smlc::ComplexVector b = smlc::frequency_response(ref, f);
  double worst = 0;
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    worst = std::max(worst, std::abs(a(i) - b(i)) / std::abs(b(i)));
  }
  // Two realisations of one loop (the scenario's PID in A/um on a plant in um, the benchmark's
  // in A/track on tracks): equal to rounding, amplified near the lightly damped modes.
  std::cout << "lifted vs the benchmark's Ts equivalent: worst relative difference " << worst
            << "\n";
  EXPECT_LT(worst, 1e-9);
  const smlc::StabilityMargins ours = smlc::stability_margins(l);
  const smlc::ieej::LoopSummary bench = smlc::ieej::baseline_summary(m);
  // Both refine crossings to well below 1e-9 Hz; their grids differ (log 20000 points here,
  // linear 0.1 Hz there), the refined values do not.
  EXPECT_NEAR(ours.crossover_hz, bench.crossover_hz, 1e-6 * bench.crossover_hz);
  EXPECT_NEAR(ours.gain_margin_db, bench.gain_margin_db, 1e-6);
  std::cout << "crossover " << ours.crossover_hz << " Hz (benchmark " << bench.crossover_hz
            << "), gain margin " << ours.gain_margin_db << " dB (benchmark " << bench.gain_margin_db
            << ")\n";
}
