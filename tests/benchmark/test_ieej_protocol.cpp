// The IEEJ benchmark's protocol in the time domain: the baseline inside IEEJ.md's ranges at
// R = 200, and the SMLC plug-in's learning targets (issue 13) on a subset of cases.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "smlc/batch/batch.hpp"
#include "smlc/benchmark/ieej.hpp"

namespace {

using namespace smlc::ieej;

const std::vector<double>& table() {
  static const std::vector<double> t = generate_rro_table(1);
  return t;
}

CaseMetrics run(int c, bool learn, int revolutions = 200, bool noise = true) {
  RunOptions o;
  o.revolutions = revolutions;
  o.noise = noise;
  const PlugInConfig p = tuned_plugin();
  return simulate_case(ieej_case(c), table(), learn ? &p : nullptr, o);
}

// IEEJ.md: with the public table an independent re-implementation measured NRPE 3 sigma 7.9 to
// 9.5 %TP and RPEpp 11.0 to 12.5 %TP at R = 200; the benchmark's plotting script expects 7..10
// and 10..14. Our noise streams and table differ (same statistics). Statistical tolerance: the
// NRPE 3 sigma of 198 x 220 samples has a relative standard error of ~0.35 % (chi-square with
// 43 340 degrees of freedom), far inside the ranges; the RPE of a sector averages 198 NRPE
// samples (sigma ~0.2 %TP), which inflates RPEpp by ~0.5 to 1 %TP: the plotting script's range
// holds it. Cases: nominal, the two detuned extremes of IEEJ.md's text and a G2 model.
TEST(IeejProtocol, BaselineInsideIeejRangesAtR200) {
  for (int c : {1, 15, 19, 30}) {
    const CaseMetrics m = run(c, false);
    EXPECT_TRUE(m.stable) << c;
    EXPECT_EQ(m.revolutions_used, 198) << c;  // 200 revolutions minus the first 10 ms
    EXPECT_GE(m.nrpe_3sigma_pct, 7.0) << c;
    EXPECT_LE(m.nrpe_3sigma_pct, 10.0) << c;
    EXPECT_GE(m.rpe_pp_pct, 10.0) << c;
    EXPECT_LE(m.rpe_pp_pct, 14.0) << c;
    EXPECT_GT(m.pes_3sigma_pct, m.nrpe_3sigma_pct) << c;
  }
}
// Issue 13's learning targets with the tuned plug-in at R = 200 on the nominal case and the
// three hardest of the tuning run (15: 0.35 dB gain margin; 19 and 30: the 5 kHz and 3 kHz
// modes shifted or sign-changed): stable, predicted factor < 1, RPEpp <= 0.7 of the
// baseline's, NRPE 3 sigma within 5 % of the baseline's (same noise streams for both). Over
// all 30 cases at R = 200 the tuning run measured RPEpp ratios 0.49..0.68 and NRPE ratios
// 1.013..1.031: the bounds are the targets, not fitted to these numbers.
TEST(IeejProtocol, LearningTargetsOnASubsetAtR200) {
  for (int c : {1, 15, 19, 30}) {
    const CaseMetrics b = run(c, false);
    const CaseMetrics s = run(c, true);
    ASSERT_TRUE(b.stable && s.stable) << c;
    EXPECT_LT(plugin_floquet_factor(ieej_case(c), tuned_plugin()), 1.0) << c;
    EXPECT_LE(s.rpe_pp_pct, 0.7 * b.rpe_pp_pct) << c;
    EXPECT_LE(s.nrpe_3sigma_pct, 1.05 * b.nrpe_3sigma_pct) << c;
  }
}

// The 1x..3x runout harmonics at least 40 dB below the baseline's. With noise, the RPE's
// harmonic amplitude has a noise floor of ~2 sigma_NRPE / sqrt(220 R) (0.026 %TP at R = 200,
// 0.011 at R = 1000), above 40 dB below the baseline's 2x and 3x (0.0074, 0.0031 %TP): the
// target is measurable only without noise; there, at the protocol's R = 1000 (the mean over
// revolutions includes the learning transient from t = 0).
TEST(IeejProtocol, RunoutHarmonicsFortyDecibelsBelowNoiseFree) {
  const CaseMetrics b = run(1, false, 1000, false);
  const CaseMetrics s = run(1, true, 1000, false);
  for (int h = 0; h < 3; ++h) {
    EXPECT_LE(s.harmonic_amp_pct[h], 0.01 * b.harmonic_amp_pct[h]) << "harmonic " << h + 1;
  }
}

// The Floquet factor against the simulated decay: with a gain beyond the stable range the
// factor exceeds 1 and the simulation diverges; at the tuned gain both converge.
TEST(IeejProtocol, FloquetFactorPredictsDivergence) {
  PlugInConfig p = tuned_plugin();
  p.N = 50;
  p.sp_over_h = 0;
  p.lead_samples = 3;
  p.KL = 6000;  // N = 50, Dirac kernel: diverges on case 19 (scan: factor 1.68)
  const double f = plugin_floquet_factor(ieej_case(19), p);
  EXPECT_GT(f, 1.0);
  RunOptions o;
  o.revolutions = 400;
  o.noise = false;
  const CaseMetrics m = simulate_case(ieej_case(19), table(), &p, o);
  EXPECT_FALSE(m.stable) << "factor " << f << " but RPEpp " << m.rpe_pp_pct;
}

// Far beyond the stable range the monodromy matrix overflows: no factor (-1, printed "-"),
// not whatever Eigen's solver left in its workspace (the convergence analysis' failure of
// the same kind gave factors that changed from run to run, docs/convergence.md).
TEST(IeejProtocol, FloquetFactorOfAnOverflowingMonodromyIsNone) {
  PlugInConfig p = tuned_plugin();
  p.KL = 1e200;
  EXPECT_EQ(plugin_floquet_factor(ieej_case(1), p), -1.0);
}

// Bit for bit, two doubles (NaN equal to NaN of the same bits).
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_metrics(const CaseMetrics& got, const CaseMetrics& want, const std::string& at) {
  EXPECT_EQ(got.case_number, want.case_number) << at;
  EXPECT_EQ(got.stable, want.stable) << at;
  EXPECT_EQ(got.revolutions_used, want.revolutions_used) << at;
  EXPECT_TRUE(same_bits(got.nrpe_3sigma_pct, want.nrpe_3sigma_pct)) << at;
  EXPECT_TRUE(same_bits(got.rpe_pp_pct, want.rpe_pp_pct)) << at;
  EXPECT_TRUE(same_bits(got.pes_3sigma_pct, want.pes_3sigma_pct)) << at;
  for (int h = 0; h < 3; ++h) {
    EXPECT_TRUE(same_bits(got.harmonic_amp_pct[h], want.harmonic_amp_pct[h])) << at << " h" << h;
  }
  ASSERT_EQ(got.rpe_pct.size(), want.rpe_pct.size()) << at;
  ASSERT_EQ(got.nrpe_psd.size(), want.nrpe_psd.size()) << at;
  for (std::size_t i = 0; i < got.rpe_pct.size(); ++i) {
    EXPECT_TRUE(same_bits(got.rpe_pct[i], want.rpe_pct[i])) << at << " sector " << i;
  }
  for (std::size_t i = 0; i < got.nrpe_psd.size(); ++i) {
    EXPECT_TRUE(same_bits(got.nrpe_psd[i], want.nrpe_psd[i])) << at << " bin " << i;
  }
}

// The cases on SIMD lanes (simulate_cases, what `smlc benchmark ieej` runs) give each case's
// simulate_case bits, on every version of the loop this machine runs (8, 4 and 2 lanes; the
// sanitizer build: 2), with the noise on and a partly filled last group. The plug-in at a gain
// beyond its stable range (FloquetFactorPredictsDivergence) makes some cases diverge, each at
// its own sample, while the others of the same lane group run on.
TEST(IeejProtocol, CasesOnLanesGiveEachCasesBits) {
  PlugInConfig wild = tuned_plugin();
  wild.N = 50;
  wild.sp_over_h = 0;
  wild.lead_samples = 3;
  wild.KL = 6000;
  const PlugInConfig tuned = tuned_plugin();
  RunOptions o;
  o.revolutions = 120;
  std::vector<IeejModel> models;
  for (int c : {19, 1, 15, 30, 5, 22, 10, 2, 27}) models.push_back(ieej_case(c));
  int compared = 0, stopped = 0, ran_on = 0;
  for (const char* isa : {"avx512f", "avx2", "x86-64"}) {
    if (!smlc::batch::batch_isa_supported(isa)) continue;
    for (const PlugInConfig* p : std::array<const PlugInConfig*, 3>{nullptr, &tuned, &wild}) {
      const std::vector<CaseMetrics> got = simulate_cases(models, table(), p, o, isa);
      ASSERT_EQ(got.size(), models.size());
      for (std::size_t i = 0; i < models.size(); ++i) {
        const CaseMetrics want = simulate_case(models[i], table(), p, o);
        expect_same_metrics(got[i], want,
                            std::string(isa) + " case " + std::to_string(models[i].case_number) +
                                (p == &wild ? " wild"
                                 : p        ? " smlc"
                                            : " baseline"));
        if (p == &wild) (want.stable ? ran_on : stopped) += 1;
      }
      ++compared;
    }
  }
  EXPECT_GE(compared, 3) << "the baseline version runs everywhere";
  EXPECT_GT(stopped, 0) << "no case diverged: the per-lane stop is not exercised";
  EXPECT_GT(ran_on, 0) << "every case diverged: lanes running on past a stopped one are not";
  EXPECT_EQ(simulate_lanes("x86-64"), 2);
  EXPECT_THROW((void)simulate_cases(models, table(), nullptr, o, "avx9"), std::invalid_argument);
}

}  // namespace
