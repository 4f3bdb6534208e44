// The plug-in repetitive controller (kernel/repetitive.hpp) and its analysis
// (analysis/repetitive.hpp), issue 14: exact period, Q = 1, noise-free loop: the repeatable error
// removed to machine precision within the predicted number of periods; per-harmonic rates with a
// Q-filter on the paper's VCM against the prediction; saved, restored and continued state gives
// the bits of an uninterrupted run; the stability message; the kernel's refusals.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>
#include <vector>

#include "smlc/analysis/loop_response.hpp"
#include "smlc/analysis/repetitive.hpp"
#include "smlc/kernel/repetitive.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using namespace smlc;
using Plugin = RepetitivePlugin<double>;

// RMS of e over period j (0-based) of N samples.
double period_rms(const std::vector<double>& e, std::int64_t n, int j) {
  double s = 0;
  for (std::int64_t i = j * n; i < (j + 1) * n; ++i)
    s += e[static_cast<std::size_t>(i)] * e[static_cast<std::size_t>(i)];
  return std::sqrt(s / static_cast<double>(n));
}

// The toy loop y[k+1] = u[k] + d[k] (P = z^-1) under C = 0.5: T = 0.5/(z + 0.5). With k_r = 1 and
// a one-sample lead, lambda(z) = 1 - z T = 0.5 (z + 1)/(z + 0.5): |lambda| <= 2/3 (at DC).
TEST(Repetitive, ExactPeriodQOneRemovesTheRepeatableErrorToMachinePrecisionInThePredictedPeriods) {
  constexpr double fs = 1000.0;
  constexpr int n = 40;
  const RepetitiveConfig rc{.period_s = n / fs, .kr = 1.0, .lead_samples = 1};
  const StateSpace t_map(Matrix::Constant(1, 1, -0.5), Matrix::Constant(1, 1, 1.0),
                         Matrix::Constant(1, 1, 0.5), Matrix::Zero(1, 1), 1.0 / fs);
  const analysis::RepetitiveCheck chk = analysis::check_repetitive(rc, fs, t_map, 5);
  ASSERT_TRUE(chk.stable) << chk.message;
  EXPECT_NEAR(chk.worst_factor, 2.0 / 3.0, 1e-12);  // at DC, exactly 2/3 (rounding only)
  EXPECT_NEAR(chk.harmonic_factor[0], 2.0 / 3.0, 1e-12);
  // e falls from its first period's size to 1e-12 of it: machine precision for this loop (its
  // rounding floor, where e stops falling, is 1.8e-13 of the first period: the rounding of the
  // disturbance and of the memory's sums).
  constexpr double kRatio = 1e-12;  // the rounding floor, measured: 1.8e-13 of the first period
  const int predicted = analysis::periods_to(chk.worst_factor, kRatio);
  EXPECT_EQ(predicted, 69);  // log(1e-12)/log(2/3) = 68.1
  Plugin p;
  const std::array<double, 1> num{0.5}, den{1.0};
  std::array<Plugin::Block, 1> c{};
  ASSERT_EQ(c[0].init_tf(num, den), InitStatus::kOk);
  ASSERT_EQ(p.init(rc, 1.0 / fs, c, 1), InitStatus::kOk);
  const int periods = predicted + 6;
  std::vector<double> e;
  double y = 0;
  for (int k = 0; k < periods * n; ++k) {
    const double th = 2 * std::numbers::pi * k / n;
    const double d = 0.3 + std::sin(th) + 0.5 * std::cos(3 * th + 1.0);
    e.push_back(y);
    y = p.step(y).u + d;
  }
  const double first = period_rms(e, n, 0);
  // Period 1 has w = 0 (the memory is empty); the decay by lambda starts with period 2, so the
  // prediction is reached at 1 + predicted periods.
  EXPECT_LE(period_rms(e, n, predicted + 1), kRatio * first);
  for (int j = predicted + 1; j < periods; ++j) EXPECT_LE(period_rms(e, n, j), kRatio * first) << j;
  // The rate itself: the DC share dominates; its ratio per period is 2/3 to 1e-3 (the harmonics
  // 1 and 3, |lambda| 0.666 and 0.655, still add a share of a few 1e-4 over periods 20..30).
  const double rate = std::pow(period_rms(e, n, 30) / period_rms(e, n, 20), 0.1);
  EXPECT_NEAR(rate, 2.0 / 3.0, 1e-3);
  EXPECT_GT(period_rms(e, n, predicted / 2), 1e-9 * first);  // not there long before
}

// The paper's VCM at 100 kHz under its PD (as an LTI chain) with a 100 Hz disturbance (N = 1000
// samples): the error falls to 10 % within the periods predicted by the slowest
// harmonic's |Q (1 - k_r z^k T)|.
struct VcmLoop {
  static constexpr double fs = 100e3;
  static constexpr double f0 = 100.0;
  static constexpr double K = 3.383e-5, Lambda = 1466.0;
  StateSpace plant = vcm_discrete(fs);
  sim::LtiPlant<16> lti;
  Plugin p;
  VcmLoop(const RepetitiveConfig& rc) {
    EXPECT_TRUE(sim::init_lti_plant(lti, plant));
    const std::array<double, 2> num{K * (fs + Lambda), -K * fs}, den{1.0, 0.0};
    std::array<Plugin::Block, 1> c{};
    EXPECT_EQ(c[0].init_tf(num, den), InitStatus::kOk);
    EXPECT_EQ(p.init(rc, 1.0 / fs, c, 1), InitStatus::kOk);
  }
  static double d_at(std::int64_t k) {
    const double th = 2 * std::numbers::pi * f0 * static_cast<double>(k) / fs;
    return 0.01 * (0.1 + std::sin(th) + 0.5 * std::sin(2 * th) + 0.25 * std::sin(4 * th));
  }
  double tick(std::int64_t k) {
    const double e = lti.output();
    lti.step(p.step(e).u + d_at(k), 0.0);
    return e;
  }
  StateSpace t_map() const {
    return analysis::loop_system(plant, PidConfig{.K = K, .Lambda = Lambda}, 0,
                                 analysis::Response::kComplementary);
  }
};

// k_r = 0.3, a 4-sample lead, a 41-tap Q-filter at 2 kHz, on the 100 Hz period.
const RepetitiveConfig kVcmRc{.period_s = 1.0 / VcmLoop::f0,
                              .kr = 0.3,
                              .lead_samples = 4,
                              .q_half_order = 20,
                              .q_cutoff_hz = 2000.0};

TEST(Repetitive, ErrorFallsWithinThePredictedPeriodsOnTheVcm) {
  const RepetitiveConfig rc = kVcmRc;
  VcmLoop loop(rc);
  const analysis::RepetitiveCheck chk =
      analysis::check_repetitive(rc, VcmLoop::fs, loop.t_map(), 4);
  ASSERT_TRUE(chk.stable) << chk.message;
  const std::int64_t n = chk.period_samples;
  ASSERT_EQ(n, 1000);
  std::vector<double> e;
  for (std::int64_t k = 0; k < 9 * n; ++k) e.push_back(loop.tick(k));
  double worst = 0;
  for (double f : chk.harmonic_factor) worst = std::max(worst, f);
  const double first = period_rms(e, n, 0);
  // The slowest harmonic present sets the pace: to 10 % of the first period within the
  // predicted periods plus one (period 1 runs with an empty memory). Measured: 0.049 at period
  // 9 (predicted 1 + 7). Below a few percent the decay slows (1 % at period 16, not 1 + 13): the
  // start's transient left content between the harmonics, where |lambda| is nearer 1; that tail
  // is not the harmonics' rate and is not asserted.
  const int p10 = analysis::periods_to(worst, 0.1);
  std::printf("worst harmonic factor %.5f: predicted %d periods to 10 %%\n", worst, p10);
  EXPECT_EQ(p10, 7);
  EXPECT_LE(period_rms(e, n, p10 + 1), 0.1 * first);
}

TEST(Repetitive, SavedRestoredAndContinuedGivesTheBitsOfAnUninterruptedRun) {
  const RepetitiveConfig rc = kVcmRc;
  VcmLoop whole(rc), part(rc);
  std::vector<double> a, b;
  for (std::int64_t k = 0; k < 6000; ++k) a.push_back(whole.tick(k));
  for (std::int64_t k = 0; k < 2500; ++k) b.push_back(part.tick(k));
  // Save the RC's learned state (memory and sample count) as plain values; restore it into a
  // fresh controller; the baseline chain and the plant continue as they are.
  const std::vector<double> saved(part.p.learner().memory().begin(),
                                  part.p.learner().memory().end());
  const std::int64_t count = part.p.learner().sample_count();
  ASSERT_EQ(part.p.learner().memory_bytes(), (1000 + 20 + 1) * sizeof(double));
  part.p.learner().reset();
  ASSERT_EQ(part.p.learner().init(rc, 1.0 / VcmLoop::fs), InitStatus::kOk);
  std::copy(saved.begin(), saved.end(), part.p.learner().memory().begin());
  part.p.learner().set_sample_count(count);
  for (std::int64_t k = 2500; k < 6000; ++k) b.push_back(part.tick(k));
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(Repetitive, UnstableSettingIsNamedWithItsFrequency) {
  const RepetitiveConfig rc{.period_s = 1.0 / VcmLoop::f0, .kr = 1.5, .lead_samples = 0};
  VcmLoop loop(rc);
  const analysis::RepetitiveCheck chk =
      analysis::check_repetitive(rc, VcmLoop::fs, loop.t_map(), 4);
  EXPECT_FALSE(chk.stable);
  EXPECT_NE(chk.message.find("unstable"), std::string::npos) << chk.message;
  EXPECT_NE(chk.message.find("lower k_r = 1.5"), std::string::npos) << chk.message;
  // A fractional period is rounded, and the message says by how much.
  const RepetitiveConfig frac{.period_s = 1.0 / 60.0,
                              .kr = 0.3,
                              .lead_samples = 4,
                              .q_half_order = 20,
                              .q_cutoff_hz = 2000.0};
  const analysis::RepetitiveCheck f =
      analysis::check_repetitive(frac, VcmLoop::fs, loop.t_map(), 2);
  EXPECT_EQ(f.period_samples, 1667);
  EXPECT_NE(f.message.find("rounded to N = 1667"), std::string::npos) << f.message;
}

TEST(Repetitive, KernelRefusesWhatItCannotRun) {
  RepetitiveController<double> c;
  EXPECT_EQ(c.init({.period_s = 0.01, .kr = -1}, 1e-5), InitStatus::kBadGain);
  EXPECT_EQ(c.init({.period_s = 0, .kr = 1}, 1e-5), InitStatus::kBadPeriod);
  EXPECT_EQ(c.init({.period_s = 0.01, .kr = 1, .q_half_order = 3, .q_cutoff_hz = 6e4}, 1e-5),
            InitStatus::kBadOption);  // cutoff above Nyquist
  // N = 10 samples cannot hold a filter reach of 8 and a lead of 2.
  EXPECT_EQ(
      c.init({.period_s = 1e-4, .kr = 1, .lead_samples = 2, .q_half_order = 8, .q_cutoff_hz = 1e3},
             1e-5),
      InitStatus::kBadPeriod);
  // The Q-filter: DC gain 1, symmetric (zero phase).
  const RepetitiveConfig q{.period_s = 0.01, .kr = 1, .q_half_order = 5, .q_cutoff_hz = 2e3};
  ASSERT_EQ(c.init(q, 1e-5), InitStatus::kOk);
  double sum = 0;
  for (double t : c.taps()) sum += t;
  EXPECT_NEAR(sum, 1.0, 1e-15);  // normalised sum, rounding of 11 terms
  for (int j = 0; j < 5; ++j) EXPECT_EQ(c.taps()[j], c.taps()[10 - j]);
  EXPECT_NEAR(analysis::repetitive_q_response(q, 1e5, 0.0), 1.0, 1e-15);
}

}  // namespace
