// scenarios/examples/vcm_pid_notch_smlc.toml (issue 12's "done when"), at a short duration: the
// paper's VCM under a PID with notches at Ts/2, sensor-side runout (harmonics and a table),
// flutter and force noise; the SMLC plug-in must converge by the analysis, remove each runout
// harmonic from the PES to at least 40 dB below the baseline's, and keep NRPE 3 sigma within
// 5 % of the baseline's. The file's own 1500 revolutions: docs/scenario.md has its table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "smlc/analysis/convergence.hpp"
#include "smlc/analysis/metrics.hpp"
#include "smlc/scenario/run.hpp"
#include "smlc/scenario/scenario.hpp"

namespace sc = smlc::scenario;
namespace an = smlc::analysis;
namespace {

TEST(ExamplePidNotchSmlc, PluginRemovesTheRunoutHarmonicsAndKeepsTheNrpe) {
  sc::LoadOptions opt;
  // 400 revolutions (3.3 s), the first 120 (1 s) discarded: the three harmonics are already
  // 53 to 62 dB below the baseline's (printed below; 62 to 69 dB over the file's 1500
  // revolutions), and the run stays short.
  opt.overrides = {"duration_periods=400", "metrics.discard_s=1.0"};
  const sc::LoadResult r = sc::load_scenario(
      std::string(SMLC_SOURCE_DIR) + "/scenarios/examples/vcm_pid_notch_smlc.toml", opt);
  ASSERT_TRUE(r.ok()) << r.problems_text();
  const sc::Scenario& s = *r.scenario;
  sc::RunOptions ro;
  ro.psd = false;
  const sc::RunOutput out = sc::run_scenario(s, ro);
  ASSERT_EQ(out.controllers.size(), 2u);
  const sc::ControllerOutcome& pid = out.controllers[0];
  const sc::ControllerOutcome& plug = out.controllers[1];
  ASSERT_EQ(pid.name, "pid");
  ASSERT_EQ(plug.name, "smlc_pid");
  ASSERT_EQ(plug.status, smlc::sim::RunStatus::kOk);
  // Tuned with the analysis: it converges (factor below 1) on the whole multirate loop.
  ASSERT_TRUE(plug.convergence.has_value()) << plug.convergence_error.value_or("");
  EXPECT_EQ(plug.convergence->verdict, an::Verdict::kConverges);
  EXPECT_LT(plug.convergence->exact.factor_per_period, 1.0);
  ASSERT_TRUE(pid.metrics.repeatable && plug.metrics.repeatable);
  const an::RepeatableMetrics& b = *pid.metrics.repeatable;
  const an::RepeatableMetrics& p = *plug.metrics.repeatable;
  EXPECT_EQ(b.sectors, 220);
  ASSERT_EQ(out.geometry.window_periods, 1);  // a revolution is one period: cycles = n
  for (const int n : s.runout.harmonic_orders) {
    const double ab = an::rpe_harmonic_amplitude(b, n);  // one revolution = one period
    const double ap = an::rpe_harmonic_amplitude(p, n);
    const double db = 20.0 * std::log10(ap / ab);
    std::printf("runout harmonic %d: baseline %.4g um, plug-in %.4g um (%.1f dB)\n", n, ab, ap, db);
    EXPECT_LE(db, -40.0) << "harmonic " << n;  // the target, not a tolerance
  }
  const double nrpe = p.nrpe_3sigma / b.nrpe_3sigma;
  std::printf("NRPE 3 sigma: baseline %.4g um, plug-in %.4g um (ratio %.4f)\n", b.nrpe_3sigma,
              p.nrpe_3sigma, nrpe);
  EXPECT_LE(nrpe, 1.05);  // the target
  EXPECT_LT(p.rpe_pp, b.rpe_pp);
}

// The RPE's harmonic amplitude against a known revolution: a mean, two harmonics.
TEST(ExamplePidNotchSmlc, RpeHarmonicAmplitudeOfAKnownRevolution) {
  an::RepeatableMetrics m;
  m.sectors = 220;
  for (int j = 0; j < 220; ++j) {
    const double a = 2.0 * 3.14159265358979323846 * j / 220.0;
    m.rpe.push_back(0.25 + 1.5 * std::cos(3 * a + 0.7) + 0.5 * std::sin(110 * a + 0.3));
  }
  // Rounding of a 220-term sum of O(1) values: 1e-13.
  EXPECT_NEAR(an::rpe_harmonic_amplitude(m, 0), 0.25, 1e-13);
  EXPECT_NEAR(an::rpe_harmonic_amplitude(m, 3), 1.5, 1e-13);
  EXPECT_NEAR(an::rpe_harmonic_amplitude(m, 2), 0.0, 1e-13);
  // Nyquist (cycles = sectors/2): only the cosine part of the component survives sampling.
  EXPECT_NEAR(an::rpe_harmonic_amplitude(m, 110), 0.5 * std::abs(std::sin(0.3)), 1e-13);
  EXPECT_THROW((void)an::rpe_harmonic_amplitude(m, 111), std::invalid_argument);
}

}  // namespace
