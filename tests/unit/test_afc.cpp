// Adaptive feedforward cancellation (kernel/afc.hpp, analysis/afc.hpp), issue 14: each selected
// harmonic removed at its predicted rate on the paper's VCM at two rates, an unselected one
// left alone, the learned state saved, restored and continued bit for bit, the kernel's refusals.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>
#include <vector>

#include "period_bin.hpp"
#include "smlc/analysis/afc.hpp"
#include "smlc/analysis/loop_response.hpp"
#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using namespace smlc;

// The paper's VCM under its PD (an LTI chain), the AFC's w entering with the error:
// u = C (w - e), so the map from w to e is T = PC/(1 + PC).
struct Loop {
  double fs;
  double f0;
  static constexpr double K = 3.383e-5, Lambda = 1466.0;
  StateSpace plant;
  sim::LtiPlant<16> lti;
  LtiController<double> pd;
  AdaptiveFeedforwardController<double> afc;
  Loop(double rate, double f, const AfcConfig& c) : fs(rate), f0(f), plant(vcm_discrete(rate)) {
    EXPECT_TRUE(sim::init_lti_plant(lti, plant));
    const std::array<double, 2> num{K * (fs + Lambda), -K * fs}, den{1.0, 0.0};
    std::array<LtiController<double>::Block, 1> b{};
    EXPECT_EQ(b[0].init_tf(num, den), InitStatus::kOk);
    EXPECT_EQ(pd.init(b, 1), InitStatus::kOk);
    EXPECT_EQ(afc.init(c, 1.0 / fs), InitStatus::kOk);
  }
  static StateSpace g_map(double rate) {
    return analysis::loop_system(vcm_discrete(rate), PidConfig{.K = K, .Lambda = Lambda}, 0,
                                 analysis::Response::kComplementary);
  }
  // Eq. (23)'s harmonics 1, 2, 4 at f0 (without its bias) plus a third harmonic.
  [[nodiscard]] double d_at(std::int64_t k) const {
    const double th = 2 * std::numbers::pi * f0 * static_cast<double>(k) / fs;
    return 0.01 * (std::sin(th) + 0.5 * std::sin(2 * th) + 0.3 * std::sin(3 * th) +
                   0.25 * std::sin(4 * th));
  }
  double tick(std::int64_t k) {
    const double e = lti.output();
    const double w = afc.step(e).w;
    lti.step(pd.step(e - w).u + d_at(k), 0.0);
    return e;
  }
};

using test::period_bin;

TEST(Afc, EachSelectedHarmonicFallsAtItsPredictedRateOnTwoLoops) {
  for (const double fs : {100e3, 20e3}) {
    const double f0 = 100.0;
    const std::int64_t n = static_cast<std::int64_t>(fs / f0);
    const StateSpace g = Loop::g_map(fs);
    const AfcConfig c = analysis::tune_afc({1, 2, 4}, 1 / f0, fs, g, 0.5);
    const analysis::AfcPrediction pred = analysis::predict_afc(c, fs, g);
    ASSERT_TRUE(pred.stable);
    Loop loop(fs, f0, c);
    std::vector<double> e;
    for (std::int64_t k = 0; k < 14 * n; ++k) e.push_back(loop.tick(k));
    const int orders[3] = {1, 2, 4};
    for (int i = 0; i < 3; ++i) {
      const int h = orders[i];
      const double ratio =
          std::pow(std::abs(period_bin(e, n, 13, h)) / std::abs(period_bin(e, n, 5, h)), 1.0 / 8.0);
      std::printf("fs %g: harmonic %d: predicted %.5f simulated %.5f\n", fs, h,
                  pred.factor_per_period[static_cast<std::size_t>(i)], ratio);
      // The bin also sees the other harmonics' decaying modes (not periodic, so they leak into
      // every bin) and the mode pair's own partner: 2 % over 8 periods.
      EXPECT_NEAR(ratio / pred.factor_per_period[static_cast<std::size_t>(i)], 1.0, 0.02)
          << "fs " << fs << " harmonic " << h;
    }
    // The third harmonic is not selected: it stays (its steady share under the loop).
    EXPECT_GT(std::abs(period_bin(e, n, 13, 3)), 0.5 * std::abs(period_bin(e, n, 1, 3)));
  }
}

TEST(Afc, SavedRestoredAndContinuedGivesTheBitsOfAnUninterruptedRun) {
  const double fs = 100e3, f0 = 60.0;  // fs/f0 not an integer: the rational phase clock
  const AfcConfig c = analysis::tune_afc({0, 1, 2, 4}, 1 / f0, fs, Loop::g_map(fs), 0.5);
  Loop whole(fs, f0, c), part(fs, f0, c);
  std::vector<double> a, b;
  for (std::int64_t k = 0; k < 7000; ++k) a.push_back(whole.tick(k));
  for (std::int64_t k = 0; k < 3001; ++k) b.push_back(part.tick(k));
  const auto ca = part.afc.cos_coefficients();
  const auto sa = part.afc.sin_coefficients();
  const PhaseClock::Raw clock = part.afc.clock().raw();
  ASSERT_EQ(part.afc.init(c, 1.0 / fs), InitStatus::kOk);  // a fresh controller
  part.afc.cos_coefficients() = ca;
  part.afc.sin_coefficients() = sa;
  part.afc.clock().set_raw(clock);
  for (std::int64_t k = 3001; k < 7000; ++k) b.push_back(part.tick(k));
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

TEST(Afc, KernelRefusesWhatItCannotRun) {
  AdaptiveFeedforwardController<double> k;
  AfcConfig c;
  c.period_s = 0.01;
  EXPECT_EQ(k.init(c, 1e-5), InitStatus::kBadBasis);  // no harmonic
  c.count = 2;
  c.harmonics[0] = {.order = 1, .mu = 0.1, .phase_rad = 0};
  c.harmonics[1] = {.order = 1, .mu = 0.1, .phase_rad = 0};
  EXPECT_EQ(k.init(c, 1e-5), InitStatus::kBadBasis);  // twice the same harmonic
  c.harmonics[1] = {.order = 500, .mu = 0.1, .phase_rad = 0};
  EXPECT_EQ(k.init(c, 1e-5), InitStatus::kBadBasis);  // 50 kHz: at Nyquist
  c.harmonics[1] = {.order = 2, .mu = -0.1, .phase_rad = 0};
  EXPECT_EQ(k.init(c, 1e-5), InitStatus::kBadGain);
  c.harmonics[1] = {.order = 2, .mu = 0.1, .phase_rad = 0};
  EXPECT_EQ(k.init(c, 1e-5), InitStatus::kOk);
  EXPECT_EQ(k.memory_bytes(), 2 * 2 * sizeof(double));
}

}  // namespace
