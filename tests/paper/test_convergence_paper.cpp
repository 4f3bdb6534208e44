// DESIGN.md section 3 ("Convergence needs phase", "Prediction") on the paper's VCM (Eq. 22,
// Table 1, Pade(3) delay, Td = 88 us) at 100 kHz with the Eq. (23) disturbance at 60 Hz:
// the convergence factor predicted by smlc::analysis against the per-period error decay measured
// through the simulator (the same closed-loop code), for converging and diverging settings.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "smlc/analysis/convergence.hpp"
#include "smlc/faults/large_basis.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using namespace smlc;

constexpr double kFs = 100e3;
// The PD design of docs/convergence.md: crossover 700 Hz, Lambda = omega_c / 3.
constexpr double kLambda = 2.0 * std::numbers::pi * 700.0 / 3.0;
const double kK = 2.0 * std::numbers::pi * 700.0 / (1.3e8 * std::sqrt(1.0 + 1.0 / 9.0));

struct Setting {
  int n;
  double natural_gain;  // K_L h / K
  double sp_over_h;
  int lead;
  double f0_hz = 60.0;  // the learning period T = 1/f0 and the disturbance's fundamental
};

SmlcConfig smlc_config(const Setting& s) {
  SmlcConfig c;
  c.K = kK;
  c.Lambda = kLambda;
  c.N = s.n;
  c.period_s = 1.0 / s.f0_hz;
  const double h = c.period_s / c.N;
  c.KL = s.natural_gain * kK / h;
  c.sp_s = s.sp_over_h * h;
  c.lead_samples = s.lead;
  return c;
}

const StateSpace& plant() {
  static const StateSpace p = vcm_discrete(kFs);
  return p;
}

analysis::ConvergenceReport predict(const Setting& s) {
  analysis::ConvergenceInputs in;
  in.plant = plant();
  in.sample_rate_hz = kFs;
  in.smlc = smlc_config(s);
  return analysis::analyze_convergence(in);
}

sim::SimulationResult run(const Setting& s, int periods, bool record_w = false,
                          double bound_um = 0.0) {
  sim::SimulationSpec spec;
  spec.plant.discrete = plant();
  spec.sample_rate_hz = kFs;
  spec.ticks = static_cast<std::int64_t>(std::ceil(periods * kFs / s.f0_hz));
  spec.input_disturbance.sinusoids.push_back(eq23_disturbance(s.f0_hz));
  sim::ControllerSpec pd;
  pd.name = "pd";
  pd.pid.K = kK;
  pd.pid.Lambda = kLambda;
  sim::ControllerSpec sm;
  sm.name = "smlc";
  sm.kind = sim::ControllerKind::kSmlc;
  sm.smlc = smlc_config(s);
  spec.controllers = {pd, sm};
  spec.record.w = record_w;
  spec.divergence.bound_um = bound_um;
  return sim::simulate(spec);
}

// The per-period factor measured from a trace (analysis::simulated_factor_per_period): the
// state's deviation from the periodic steady state shrinks (or grows) by M each repeat window of
// P samples (m periods), and so does D_w = RMS over window w of e[k] - e[k - P]. Asymptotically
// D_w / D_(w-1) -> rho(M); the simulated factor per period is the geometric mean of that ratio
// over the last `windows` windows before D reaches the rounding floor of e (D_w < 1e-12 RMS(e
// over window w); the floor itself, measured, is ~3e-14 RMS(e)), taken as the m-th root.
double measured_factor(const std::vector<double>& e, std::int64_t p, std::int64_t m, int windows) {
  const double f = analysis::simulated_factor_per_period(e, p, m, windows);
  EXPECT_TRUE(std::isfinite(f)) << "too few windows above the floor";
  return f;
}

struct Case {
  Setting s;
  int periods;
  int windows;
  double rel_tol;
};

// Predicted vs simulated, five settings; the bound is lifted so that the diverging runs reach
// their asymptotic growth. Tolerances: the ratio still carries the decaying share of the
// subdominant eigenvalues, several within a few percent of the dominant one (the ratio is seen
// to creep up to the prediction from below, e.g. 0.850, 0.855, 0.858, 0.860 vs 0.863 every 4
// windows for the lead case); a complex dominant pair (N = 25, g = 1) makes the ratio oscillate
// by +-1 % around it, averaged over 8 windows; the fast case (g = 3) hits the rounding floor
// after 10 windows, before its subdominant share has died out.
TEST(ConvergencePaper, PredictedFactorMatchesSimulatedDecay) {
  const std::vector<Case> cases = {
      {{25, 1.0, 0.0, 0}, 90, 8, 0.01},     // converges, 0.74 per period
      {{25, 3.0, 1.5, 0}, 33, 3, 0.02},     // converges fast, 0.38
      {{100, 1.0, 0.0, 0}, 180, 8, 0.01},   // diverges fast, 1.61
      {{100, 0.2, 0.0, 0}, 150, 8, 0.01},   // diverges slowly, 1.077
      {{100, 1.0, 0.0, 16}, 150, 8, 0.01},  // phase lead rescues N = 100: converges, 0.86
  };
  for (const Case& c : cases) {
    const auto pred = predict(c.s);
    const auto res = run(c.s, c.periods, false, 1e200);
    const auto& e = res.controllers[1].trace.e_um;
    const double meas =
        measured_factor(e, pred.exact.window_samples, pred.exact.window_periods, c.windows);
    char key[96], value[96];
    std::snprintf(key, sizeof key, "N%d_g%g_sp%g_lead%d", c.s.n, c.s.natural_gain, c.s.sp_over_h,
                  c.s.lead);
    std::snprintf(value, sizeof value, "predicted %.6f simulated %.6f",
                  pred.exact.factor_per_period, meas);
    RecordProperty(key, value);
    std::printf("N = %d, K_L h/K = %g, sp/h = %g, lead = %d: predicted %.5f, simulated %.5f\n",
                c.s.n, c.s.natural_gain, c.s.sp_over_h, c.s.lead, pred.exact.factor_per_period,
                meas);
    EXPECT_NEAR(meas / pred.exact.factor_per_period, 1.0, c.rel_tol)
        << "N = " << c.s.n << ", natural gain " << c.s.natural_gain << ", lead " << c.s.lead
        << ": predicted " << pred.exact.factor_per_period << ", simulated " << meas;
  }
}

// Section 3: N = 100 (the paper's experimental value) at 60 Hz and 100 kHz diverges; the
// analysis says so before the run, with the phase-limit explanation and a hint, and the
// simulation shows it: the trace ends with status diverged (bound) while the PD goes on.
TEST(ConvergencePaper, N100At60HzIsPredictedAndShownToDiverge) {
  const Setting s{100, 1.0, 0.0, 0};
  const auto pred = predict(s);
  EXPECT_EQ(pred.verdict, analysis::Verdict::kDiverges);
  EXPECT_GT(pred.exact.factor_per_period, 1.0);
  EXPECT_TRUE(pred.frequency.basis_beyond_limit);
  // DESIGN.md section 3: "near 900 Hz" for a 100 kHz loop with a ~700 Hz crossover.
  EXPECT_GT(pred.frequency.phase_limit_hz, 850.0);
  EXPECT_LT(pred.frequency.phase_limit_hz, 1100.0);
  EXPECT_FALSE(pred.hints.empty());
  const auto res = run(s, 60);
  EXPECT_EQ(res.controllers[0].status, sim::RunStatus::kOk);
  EXPECT_EQ(res.controllers[1].status, sim::RunStatus::kDiverged);
  EXPECT_EQ(res.controllers[1].diverged_cause, sim::DivergenceCause::kBound);
  ASSERT_TRUE(res.controllers[1].diverged_at_s.has_value());
  EXPECT_LT(res.controllers[1].trace.e_um.size(), res.controllers[0].trace.e_um.size());
}

// Section 3: at low K_L the divergence of N = 100 is slow enough to look converged for 20
// periods (RMS far below the PD's) and it grows by period 100.
TEST(ConvergencePaper, N100AtLowGainLooksConvergedThenDiverges) {
  const Setting s{100, 0.2, 0.0, 0};
  const auto pred = predict(s);
  EXPECT_EQ(pred.verdict, analysis::Verdict::kDiverges);
  const auto res = run(s, 100);
  const auto& pd = res.controllers[0].period_rms_um;
  const auto& sm = res.controllers[1].period_rms_um;
  ASSERT_GE(sm.size(), 60u);
  EXPECT_LT(sm[19], 0.2 * pd[19]) << "looks converged at period 20";
  const double min_rms = *std::min_element(sm.begin(), sm.end());
  EXPECT_GT(sm.back(), 10.0 * min_rms) << "grows afterwards";
}

// Section 3: N ~ 25 converges in a few periods; predicted and shown, and the learned
// feedforward approaches -d (as the kernel sees it: w~[k] against the disturbance sampled at
// t_k and held with u) while the per-period RMS falls monotonically after the first periods.
TEST(ConvergencePaper, SmallNConvergesAndLearnsMinusTheDisturbance) {
  const Setting s{25, 3.0, 1.5, 0};
  const auto pred = predict(s);
  EXPECT_EQ(pred.verdict, analysis::Verdict::kConverges);
  EXPECT_LT(pred.exact.factor_per_period, 0.5);
  const int periods = 15;
  const auto res = run(s, periods, true);
  const auto& sm = res.controllers[1];
  ASSERT_EQ(sm.status, sim::RunStatus::kOk);
  // w~ + d over the last repeat window (3 periods), relative to max |d|. Tolerance 1 %: the
  // residual is the part of d that 25 hats seen through a 1.5 h kernel cannot represent
  // (measured 0.3 %); the convergence itself contributes < 1e-6 after 15 periods.
  const std::int64_t p = pred.exact.window_samples;
  const auto n = static_cast<std::int64_t>(sm.trace.w_a.size());
  const CompositeSinusoid d1 = eq23_disturbance(60.0);
  double dev = 0, dmax = 0;
  for (std::int64_t k = n - p; k < n; ++k) {
    const double th = 2.0 * std::numbers::pi * 60.0 * static_cast<double>(k) / kFs;
    double d = d1.bias;
    for (const auto& h : d1.harmonics) d += h.amplitude * std::sin(h.order * th + h.phase_rad);
    dev = std::max(dev, std::abs(sm.trace.w_a[static_cast<std::size_t>(k)] + d));
    dmax = std::max(dmax, std::abs(d));
  }
  EXPECT_LT(dev / dmax, 0.01);
  // Monotone fall from period 1 until the RMS is within 10 % of its final value, then it
  // stays within 10 % of it.
  const auto& r = sm.period_rms_um;
  const double final_rms = r.back();
  std::size_t j = 0;
  while (j + 1 < r.size() && r[j] > 1.1 * final_rms) {
    EXPECT_LT(r[j + 1], r[j]) << "period " << j + 2;
    ++j;
  }
  EXPECT_LE(j, 8u) << "reached the floor within 8 periods";
  for (; j < r.size(); ++j) EXPECT_NEAR(r[j] / final_rms, 1.0, 0.1) << "period " << j + 1;
  // And far below the PD.
  EXPECT_LT(final_rms, 0.01 * res.controllers[0].period_rms_um.back());
}

// Issue 17 item 13: large bases at f0 = 1 Hz (P = 100 000 samples in one period; dimension
// 1010 and 5010): the structured method certifies the factor (Arnoldi took 287 s on N = 5000 and
// its failure printed "converges with factor 0"), and the simulation from rest shows it: N = 1000
// (basis content 500 Hz, within the 974 Hz phase limit) converges, N = 5000 (content 2500 Hz,
// 1528 harmonics beyond the limit) first decays, as its low harmonics learn, then grows at the
// predicted rate. The rows of the faults suite (smlc faults --only analysis_large_basis) run the
// prediction and the simulation; their windows and tolerances are stated there.
TEST(ConvergencePaper, LargeBasisAt1HzPredictedFactorMatchesSimulatedDecay) {
#ifdef SMLC_SANITIZE
  // 11.6 s in the Release build, 83 s under the sanitizers (the eigenvalues of a 5010-state
  // lifted loop at -O1): the Release build runs it; the sanitizer build runs the same analysis
  // code on the paper's smaller bases (the other ConvergencePaper and ConvergenceStructured
  // cases).
  GTEST_SKIP() << "numerics checked in the Release build; too long under the sanitizers";
#endif
  const std::vector<faults::FaultRow> rows = faults::large_basis_analysis();
  ASSERT_EQ(rows.size(), 2u);
  for (const faults::FaultRow& r : rows) {
    std::printf("%s: %s\n", r.id.c_str(), r.measured.c_str());
    EXPECT_EQ(r.values.at("certified"), 1.0) << r.measured;
    EXPECT_EQ(r.values.at("dimension"), r.id.ends_with("N1000") ? 1010 : 5010);
    EXPECT_TRUE(r.pass) << r.smlc << "\n" << r.measured;
  }
  EXPECT_LT(rows[0].values.at("predicted"), 1.0);  // N = 1000 converges
  EXPECT_GT(rows[1].values.at("predicted"), 1.0);  // N = 5000 diverges
}

// Issue 12 item 5, a loop that is not the paper's: the PD of the paper with a lag filter
// F(s) = (1 + s/wz)/(1 + s/wp) (wz = 2 pi 60, wp = 2 pi 20 rad/s: x3 gain below 20 Hz, 3 deg of
// lag at the 700 Hz crossover; Tustin) on its feedback path only, w~ at the plant input and the
// learning signal the PD's surface (s = v/K). The analysis takes the loop as G = w~ -> s from
// compose_learning_loop; the simulation runs the real kernel, with its feedback part
// v = u - w~ = -K s through F. Predicted against simulated as above.
TEST(ConvergencePaper, LagFilteredPdLoopPredictedFactorMatchesSimulatedDecay) {
  const Setting st{25, 1.0, 0.0, 0};
  const SmlcConfig c = smlc_config(st);
  const double dt = 1.0 / kFs, fs = kFs;
  const double cz = 2.0 / (dt * 2.0 * std::numbers::pi * 60.0);
  const double cp = 2.0 / (dt * 2.0 * std::numbers::pi * 20.0);
  const double b0 = (cz + 1) / (cp + 1), b1 = (1 - cz) / (cp + 1), a1 = (1 - cp) / (cp + 1);
  Matrix fa(1, 1), fb(1, 1), fc(1, 1), fd(1, 1);
  fa << -a1;
  fb << 1.0;
  fc << b1 - a1 * b0;
  fd << b0;
  const StateSpace lag(fa, fb, fc, fd, dt);
  Matrix ca(1, 1), cb(1, 1), cc(1, 1), cd(1, 1);  // C(z) = K (fs (1 - z^-1) + Lambda)
  ca << 0.0;
  cb << 1.0;
  cc << -kK * fs;
  cd << kK * (fs + kLambda);
  analysis::LoopParts parts;
  parts.plant = plant();
  parts.feedback = StateSpace(ca, cb, cc, cd, dt);
  parts.filters = lag;
  parts.signal_gain = 1.0 / kK;
  int feedback_states = 0;
  analysis::ConvergenceInputs in;
  in.learning_loop = analysis::compose_learning_loop(parts, &feedback_states);
  in.feedback_states = feedback_states;
  in.sample_rate_hz = kFs;
  in.smlc = c;
  const auto pred = analysis::analyze_convergence(in);
  ASSERT_TRUE(pred.exact.converged) << pred.exact.accuracy;
  EXPECT_LT(pred.exact.feedback_factor_per_period, 1.0);
  const double paper = predict(st).exact.factor_per_period;
  // The simulation: the kernel's u = w~ - K s; v = u - w~ through F; the plant gets F v + w~ + d.
  SlidingModeLearningController<double, 1> k;
  ASSERT_EQ(k.init(c, dt), InitStatus::kOk);
  const StateSpace& p = plant();
  Vector x = Vector::Zero(p.nstates());
  double xf = 0;
  const CompositeSinusoid d1 = eq23_disturbance(60.0);
  const int periods = 90;
  const auto ticks = static_cast<std::int64_t>(std::ceil(periods * kFs / 60.0));
  std::vector<double> e(static_cast<std::size_t>(ticks));
  for (std::int64_t i = 0; i < ticks; ++i) {
    const double th = 2.0 * std::numbers::pi * 60.0 * static_cast<double>(i) / kFs;
    double d = d1.bias;
    for (const auto& h : d1.harmonics) d += h.amplitude * std::sin(h.order * th + h.phase_rad);
    const double y = (p.C() * x)(0);
    e[static_cast<std::size_t>(i)] = y;
    const auto r = k.step(y);
    const double v = r.u - r.w;
    const double yf = fc(0, 0) * xf + fd(0, 0) * v;
    xf = fa(0, 0) * xf + v;
    x = p.A() * x + p.B().col(0) * (yf + r.w + d);
  }
  // 10 windows (30 periods): the dominant eigenvalue is a complex pair, whose beat makes the
  // ratio of single windows oscillate by about 1 % around it (8 windows: 1.2 % off, 10: 0.4 %).
  const double meas = measured_factor(e, pred.exact.window_samples, pred.exact.window_periods, 10);
  std::printf(
      "PD + lag filter, N = 25, K_L h/K = 1: predicted %.5f (paper loop %.5f), "
      "simulated %.5f\n",
      pred.exact.factor_per_period, paper, meas);
  EXPECT_NEAR(meas / pred.exact.factor_per_period, 1.0, 0.01);
  // The filter matters: its phase lag at the low harmonics turns the paper loop's 0.74 per
  // period into a divergence at 1.88 (the analysis and the simulation agree).
  EXPECT_LT(paper, 1.0);
  EXPECT_GT(pred.exact.factor_per_period, 1.5);
}

}  // namespace
