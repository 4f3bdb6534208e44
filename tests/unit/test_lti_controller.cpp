// Feedback controllers as LTI blocks (smlc/kernel/lti_controller.hpp) and their designers
// (smlc/lti/design.hpp): closed forms, the paper's PD written as an LTI controller against the
// built-in PD, the multirate chain's timing, non-finite inputs, lanes against scalars, and the
// learning plug-in against the built-in SMLC.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstring>
#include <numbers>
#include <random>
#include <vector>

#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/lti/design.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"
#include "smlc/sim/simulation.hpp"

namespace {

using namespace smlc;

constexpr double kFs = 100e3;
constexpr double kDt = 1.0 / kFs;
constexpr double kLambda = 1466.0;
constexpr double kK = 3.383e-5;

using Block = LtiBlock<double>;

// The paper's PD u = -K ((e - e_prev) fs + Lambda e) as C(z) = K ((fs + Lambda) - fs z^-1).
Block paper_pd_block(double k = kK, double lambda = kLambda) {
  Block b;
  const std::vector<double> num{k * (kFs + lambda), -k * kFs};
  const std::vector<double> den{1.0, 0.0};
  EXPECT_EQ(b.init_tf(num, den), InitStatus::kOk);
  return b;
}

Block block_of(const TransferFunction& g, int divisor = 1) {
  const StateSpace s = ss(g);
  Block b;
  EXPECT_EQ(b.init(s.A(), s.B(), s.C(), s.D(), divisor), InitStatus::kOk);
  return b;
}

std::vector<double> random_errors(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> e(static_cast<std::size_t>(n));
  for (double& x : e) x = g(rng);
  return e;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// --- designers: closed forms

TEST(Design, NotchGainAtCentreIsTheDampingRatio) {
  const TransferFunction n = design::notch(3000.0, 0.02, 0.4);
  const std::complex<double> at = n(std::complex<double>(0.0, 2 * std::numbers::pi * 3000.0));
  EXPECT_NEAR(std::abs(at), 0.05, 1e-14);  // (2 zn w)/(2 zd w) exactly; rounding only
  EXPECT_NEAR(std::abs(n(std::complex<double>(0.0, 0.0))), 1.0, 1e-15);
  const TransferFunction p = design::peak(500.0, 0.05, 10.0);
  EXPECT_NEAR(std::abs(p(std::complex<double>(0.0, 2 * std::numbers::pi * 500.0))), 10.0, 1e-12);
}

TEST(Design, PidFormsLeaveOutAbsentFactors) {
  const TransferFunction full = design::pid(2.0, 30.0, 0.01, 1e-4);
  ASSERT_EQ(full.den().size(), 3);  // s (tf s + 1)
  const std::complex<double> s(0.0, 2 * std::numbers::pi * 100.0);
  const std::complex<double> want = 2.0 + 30.0 / s + 0.01 * s / (1e-4 * s + 1.0);
  EXPECT_LT(std::abs(full(s) - want) / std::abs(want), 1e-14);
  EXPECT_EQ(design::pid(2.0, 0.0, 0.01, 1e-4).den().size(), 2);  // PD: no pole at 0
  EXPECT_EQ(design::pid(2.0, 3.0, 0.0, 0.0).den().size(), 2);    // PI
  EXPECT_EQ(design::pid(2.0, 0.0, 0.0, 0.0).den().size(), 1);    // P
}

TEST(Design, BadArgumentsNameTheRule) {
  const auto message = [](auto f) {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_NE(message([] { (void)design::pid(1, 0, 1, 0); }).find("improper"), std::string::npos);
  EXPECT_NE(message([] { (void)design::notch(-1, 0.1, 0.1); }).find("frequency_hz = -1"),
            std::string::npos);
  EXPECT_NE(message([] { (void)design::notch(1e3, 0.1, 0); }).find("zeta_den"), std::string::npos);
  EXPECT_NE(message([] { (void)design::lowpass(1e3, 3); }).find("order = 3"), std::string::npos);
  const TransferFunction improper(Vector::Ones(3), Vector::Ones(2));
  EXPECT_NE(message([&] {
              (void)design::discretize(improper, kDt, C2dMethod::kZoh);
            }).find("must be proper"),
            std::string::npos);
}

// --- the kernel block

TEST(LtiBlock, TransferFunctionRealisationMatchesTheDifferenceEquation) {
  // H(z) = (0.5 z^2 - 0.2 z + 0.1)/(z^2 - 1.1 z + 0.3): y[k] = 1.1 y[k-1] - 0.3 y[k-2] +
  // 0.5 u[k] - 0.2 u[k-1] + 0.1 u[k-2].
  Block b;
  const std::vector<double> num{0.5, -0.2, 0.1}, den{1.0, -1.1, 0.3};
  ASSERT_EQ(b.init_tf(num, den), InitStatus::kOk);
  const std::vector<double> u = random_errors(200, 1);
  double y1 = 0, y2 = 0, u1 = 0, u2 = 0;
  for (double uk : u) {
    const double want = 1.1 * y1 - 0.3 * y2 + 0.5 * uk - 0.2 * u1 + 0.1 * u2;
    const double got = b.step(uk);
    ASSERT_NEAR(got, want, 1e-12 * (1 + std::abs(want)));  // two orders of rounding
    y2 = y1;
    y1 = want;
    u2 = u1;
    u1 = uk;
  }
}

TEST(LtiBlock, RefusesBadShapesAndValues) {
  Block b;
  const std::vector<double> improper_num{1, 2, 3}, den{1, 0.5};
  EXPECT_EQ(b.init_tf(improper_num, den), InitStatus::kBadOption);
  const std::vector<double> num{1.0}, zero_den{0.0, 1.0};
  EXPECT_EQ(b.init_tf(num, zero_den), InitStatus::kBadGain);
  const std::vector<double> nan_num{std::nan("")}, one{1.0};
  EXPECT_EQ(b.init_tf(nan_num, one), InitStatus::kBadGain);
  EXPECT_EQ(b.init_tf(num, one, 0), InitStatus::kBadSampleTime);
  EXPECT_EQ(b.init_tf(num, one, kMaxRateDivisor + 1), InitStatus::kBadSampleTime);
}

TEST(LtiController, PaperPdAsLtiMatchesTheBuiltInPdOpenLoop) {
  PidController<double> pd;
  ASSERT_EQ(pd.init({kK, kLambda, 0.0, 0.0}, kDt), InitStatus::kOk);
  LtiController<double> lti;
  const Block b = paper_pd_block();
  ASSERT_EQ(lti.init(std::span<const Block>(&b, 1)), InitStatus::kOk);
  const std::vector<double> e = random_errors(5000, 2);
  double worst = 0, scale = 0;
  for (double ek : e) {
    const double want = pd.step(ek).u;
    const double got = lti.step(ek).u;
    worst = std::max(worst, std::abs(got - want));
    scale = std::max(scale, std::abs(want));
  }
  // Two roundings of the same three-term sum: a few ulps of the largest term (K fs e).
  EXPECT_LE(worst, 1e-14 * scale);
}

TEST(LtiController, PaperPdAsLtiMatchesTheBuiltInPdInTheClosedLoop) {
  // The paper's VCM at 100 kHz under Eq. (23)'s disturbance: the true error of both loops.
  const StateSpace plant = vcm_discrete(kFs);
  const Block b = paper_pd_block();
  sim::ClosedLoop<sim::LtiPlant<16>, PidController<double>> a;
  sim::ClosedLoop<sim::LtiPlant<16>, LtiController<double>> c;
  ASSERT_TRUE(sim::init_lti_plant(a.plant, plant));
  ASSERT_TRUE(sim::init_lti_plant(c.plant, plant));
  ASSERT_EQ(a.controller.init({kK, kLambda, 0.0, 0.0}, kDt), InitStatus::kOk);
  ASSERT_EQ(c.controller.init(std::span<const Block>(&b, 1)), InitStatus::kOk);
  a.configure({}, {}, 1, kDt);
  c.configure({}, {}, 1, kDt);
  std::vector<double> ea, ec;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * kDt;
    const double d = 0.001 + 0.01 * std::sin(2 * std::numbers::pi * 60 * t) +
                     0.005 * std::sin(2 * std::numbers::pi * 120 * t);
    ea.push_back(a.tick(d, 0.0, 0.0).e_um);
    ec.push_back(c.tick(d, 0.0, 0.0).e_um);
  }
  std::vector<double> diff(ea.size());
  for (std::size_t i = 0; i < ea.size(); ++i) diff[i] = ec[i] - ea[i];
  // Issue 12: 1e-12 relative. The loops differ by rounding in u (1e-16 relative per sample),
  // which the stable loop does not amplify beyond its sensitivity peak (about 2).
  EXPECT_LE(max_abs(diff), 1e-12 * max_abs(ea));
  EXPECT_GT(max_abs(ea), 0.0);
}

TEST(LtiChain, BlocksStepAtTheirOwnRate) {
  // Block 0 at Ts (a pure gain 2 with a one-sample delay: y = 2 u[k-1]), block 1 at Ts/2
  // (an accumulator y[j] = y[j-1] + u[j] at the fast rate), S = 2 substeps.
  Block slow, fast;
  const std::vector<double> n0{0.0, 2.0}, d0{1.0, 0.0}, n1{1.0, 0.0}, d1{1.0, -1.0};
  ASSERT_EQ(slow.init_tf(n0, d0, 1), InitStatus::kOk);
  ASSERT_EQ(fast.init_tf(n1, d1, 2), InitStatus::kOk);
  const std::array<Block, 2> blocks{slow, fast};
  LtiChain<double> chain;
  ASSERT_EQ(chain.init(blocks, 2), InitStatus::kOk);
  double acc = 0, prev_in = 0;
  for (int k = 0; k < 10; ++k) {
    const double in = k + 1.0;
    for (int j = 0; j < 2; ++j) {
      const double slow_out = 2.0 * prev_in;  // held over both substeps
      acc += slow_out;
      EXPECT_EQ(chain.step(in, j), acc) << "k " << k << " j " << j;
    }
    prev_in = in;
  }
  // A divisor that does not divide the substeps is refused.
  LtiChain<double> bad;
  EXPECT_EQ(bad.init(blocks, 3), InitStatus::kBadSampleTime);
}

TEST(LtiController, NonFiniteInputHoldsOutputAndState) {
  const Block b =
      block_of(design::discretize(design::pid(1e-3, 0.5, 1e-7, 2e-5), kDt, C2dMethod::kTustin));
  LtiController<double> c, ref;
  ASSERT_EQ(c.init(std::span<const Block>(&b, 1)), InitStatus::kOk);
  ASSERT_EQ(ref.init(std::span<const Block>(&b, 1)), InitStatus::kOk);
  const std::vector<double> e = random_errors(100, 3);
  double last = 0;
  for (int k = 0; k < 50; ++k) {
    last = c.step(e[k]).u;
    (void)ref.step(e[k]);
  }
  const StepResult<double> held = c.step(std::nan(""));
  EXPECT_EQ(held.status, StepStatus::kNonFiniteInput);
  EXPECT_EQ(held.u, last);
  // After the dropout the controller continues as if the NaN sample had not happened.
  for (int k = 50; k < 100; ++k) EXPECT_EQ(c.step(e[k]).u, ref.step(e[k]).u);
}

using L4 = Lanes<double, 4>;

template <typename S>
std::array<LtiBlock<S>, 2> pid_and_notch() {
  const StateSpace p =
      ss(design::discretize(design::pid(1e-3, 0.5, 1e-7, 2e-5), kDt, C2dMethod::kTustin));
  const StateSpace n =
      ss(design::discretize(design::notch(2500.0, 0.01, 0.3), kDt / 2, C2dMethod::kTustin, 2500.0));
  std::array<LtiBlock<S>, 2> b;
  EXPECT_EQ(b[0].init(p.A(), p.B(), p.C(), p.D(), 1), InitStatus::kOk);
  EXPECT_EQ(b[1].init(n.A(), n.B(), n.C(), n.D(), 2), InitStatus::kOk);
  return b;
}

TEST(LtiController, LanesGiveTheScalarBits) {
  constexpr int kW = 4;
  LtiController<L4> wide;
  ASSERT_EQ(wide.init(pid_and_notch<L4>(), 2), InitStatus::kOk);
  std::array<LtiController<double>, kW> one;
  for (auto& c : one) ASSERT_EQ(c.init(pid_and_notch<double>(), 2), InitStatus::kOk);
  std::array<std::vector<double>, kW> e;
  for (int l = 0; l < kW; ++l) e[l] = random_errors(400, 10 + l);
  e[1][100] = std::nan("");  // a dropout in one lane only
  e[2][200] = INFINITY;
  for (int k = 0; k < 400; ++k) {
    L4 in;
    for (int l = 0; l < kW; ++l) lanes::set_lane(in, l, e[l][k]);
    const L4 u0 = wide.step(in).u;
    const L4 u1 = wide.step_substep(1);
    for (int l = 0; l < kW; ++l) {
      const double s0 = one[l].step(e[l][k]).u;
      const double s1 = one[l].step_substep(1);
      const double w0 = lanes::get_lane(u0, l);
      const double w1 = lanes::get_lane(u1, l);
      ASSERT_EQ(std::memcmp(&s0, &w0, sizeof s0), 0) << "lane " << l << " k " << k;
      ASSERT_EQ(std::memcmp(&s1, &w1, sizeof s1), 0) << "lane " << l << " k " << k;
    }
  }
}

// --- the learning plug-in

SmlcConfig learning(double kl) {
  SmlcConfig c;
  c.K = kK;
  c.Lambda = kLambda;
  c.KL = kl;
  c.N = 25;
  c.period_s = 1.0 / 60.0;
  return c;
}

TEST(LearningPlugin, PdOfItsOwnSurfaceMatchesTheBuiltInSmlc) {
  // u = w~ - C(z) e with C = K (fs (1 - z^-1) + Lambda): the paper's u = w~ - K s (Eq. 10).
  SlidingModeLearningController<double, 1> paper;
  ASSERT_EQ(paper.init(learning(0.1), kDt), InitStatus::kOk);
  LearningPlugin<double> plug;
  const Block pd = paper_pd_block();
  ASSERT_EQ(plug.init(learning(0.1), kDt, std::span<const Block>(&pd, 1), 1,
                      InjectionPoint::kPlantInput, LearningSignal::kSurface),
            InitStatus::kOk);
  const std::vector<double> e = random_errors(4000, 4);
  double worst = 0, scale = 0;
  for (double ek : e) {
    const StepResult<double> a = paper.step(ek);
    const StepResult<double> b = plug.step(ek);
    EXPECT_EQ(a.s, b.s);  // the same surface: the same bits
    EXPECT_EQ(a.w, b.w);  // learning from the same s: the same coefficients
    worst = std::max(worst, std::abs(a.u - b.u));
    scale = std::max(scale, std::abs(a.u));
  }
  EXPECT_LE(worst, 1e-14 * scale);  // -K s against the block's sum: rounding of u only
}

TEST(LearningPlugin, LearningFromTheFeedbackOutputIsKTimesTheSurface) {
  // With s = C e = K s_paper, K_L / K gives the paper's update: w~ equal to rounding.
  SlidingModeLearningController<double, 1> paper;
  ASSERT_EQ(paper.init(learning(0.1), kDt), InitStatus::kOk);
  LearningPlugin<double> plug;
  const Block pd = paper_pd_block();
  ASSERT_EQ(plug.init(learning(0.1 / kK), kDt, std::span<const Block>(&pd, 1), 1,
                      InjectionPoint::kPlantInput, LearningSignal::kFeedback),
            InitStatus::kOk);
  const std::vector<double> e = random_errors(4000, 5);
  double worst_w = 0, scale_w = 0, prev = 0;
  for (double ek : e) {
    const StepResult<double> a = paper.step(ek);
    const StepResult<double> b = plug.step(ek);
    // C e = K (fs + Lambda) e - K fs e_prev against K ((e - e_prev) fs + Lambda e): the same sum
    // rounded differently, a few ulps of its largest terms K fs |e|, K fs |e_prev|.
    EXPECT_NEAR(b.s, kK * a.s, 1e-14 * kK * kFs * (std::abs(ek) + std::abs(prev)));
    prev = ek;
    worst_w = std::max(worst_w, std::abs(a.w - b.w));
    scale_w = std::max(scale_w, std::abs(a.w));
  }
  // Each update rounds K_L s differently (K_L/K times K s): 1e-16 relative per sample, summed
  // over 4000 samples of a random walk: well below 1e-11 of the largest w~.
  EXPECT_LE(worst_w, 1e-11 * scale_w);
  EXPECT_GT(scale_w, 0.0);
}

TEST(LearningPlugin, InjectionBeforeTheFiltersGoesThroughThem) {
  // C = gain 1 at Ts, filter = gain 3 at Ts: before the filters u = 3 (w - e), at the plant
  // input u = w - 3 e. With KL = 0 and Q = 0, w = 0: check the feedback, then the path of w~
  // through the SMLC's -Q sgn(s) (Q > 0).
  Block one, three;
  const std::vector<double> n1{1.0}, n3{3.0}, d{1.0};
  ASSERT_EQ(one.init_tf(n1, d), InitStatus::kOk);
  ASSERT_EQ(three.init_tf(n3, d), InitStatus::kOk);
  const std::array<Block, 2> blocks{one, three};
  SmlcConfig c = learning(0.0);
  c.Q = 0.5;
  LearningPlugin<double> before, at_input;
  ASSERT_EQ(
      before.init(c, kDt, blocks, 1, InjectionPoint::kBeforeFilters, LearningSignal::kFeedback),
      InitStatus::kOk);
  ASSERT_EQ(
      at_input.init(c, kDt, blocks, 1, InjectionPoint::kPlantInput, LearningSignal::kFeedback),
      InitStatus::kOk);
  // e = 2: before the filters s = C e = 2, u = 3 (-2 - 0.5 sgn(2)) = -7.5;
  // at the plant input s = F C e = 6, u = -6 - 0.5 = -6.5.
  EXPECT_EQ(before.step(2.0).u, -7.5);
  EXPECT_EQ(at_input.step(2.0).u, -6.5);
  // A fast block before the injection point cannot drive the learning at Ts.
  Block fast = one;
  ASSERT_EQ(fast.init_tf(n1, d, 2), InitStatus::kOk);
  const std::array<Block, 2> fast_first{fast, three};
  LearningPlugin<double> bad;
  EXPECT_EQ(
      bad.init(c, kDt, fast_first, 2, InjectionPoint::kBeforeFilters, LearningSignal::kFeedback),
      InitStatus::kBadOption);
}

}  // namespace
