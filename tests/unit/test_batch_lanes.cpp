// The kernel templated on SIMD lanes (smlc/kernel/simd_lanes.hpp): lane l of
// SlidingModeLearningController<Lanes<double, 8>> / PidController / DiscreteLtiStepper gives the
// same bits as the scalar kernel fed lane l's inputs, including non-finite inputs in some lanes
// only, saturation in some lanes only, and per-lane gains.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/smlc.hpp"

namespace {

constexpr int W = 8;
using L = smlc::Lanes<double, W>;
using smlc::InitStatus;
using smlc::SmlcConfig;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Lane l's error at sample k: smooth, with NaN/inf dropouts in some lanes at some samples and a
// large excursion that makes the limited lanes saturate.
double lane_error(int k, int l) {
  if ((k + 13 * l) % 409 == 0 && l % 3 != 0) return std::numeric_limits<double>::quiet_NaN();
  if ((k + 7 * l) % 997 == 0 && l == 5) return std::numeric_limits<double>::infinity();
  const double base = 0.3 * std::sin(0.0021 * k * (1 + l)) + 0.05 * std::cos(0.37 * k);
  return (k / 500) % 4 == 1 ? 40.0 * base : base;
}

SmlcConfig base_config() {
  SmlcConfig c;
  c.K = 2.3e-5;
  c.Lambda = 2500.0;
  c.KL = 0.08;
  c.N = 25;
  c.period_s = 1.0 / 60.0;
  c.sp_s = 1.5 * c.period_s / c.N;
  return c;
}

template <typename Config>
void expect_lanes_match(const std::array<Config, W>& cfg, int samples) {
  using LaneCtrl =
      std::conditional_t<std::is_same_v<Config, SmlcConfig>, smlc::SlidingModeLearningController<L>,
                         smlc::PidController<L>>;
  using ScalarCtrl =
      std::conditional_t<std::is_same_v<Config, SmlcConfig>,
                         smlc::SlidingModeLearningController<double>, smlc::PidController<double>>;
  LaneCtrl lanes;
  ASSERT_EQ(lanes.init_lanes(cfg, 1e-5), InitStatus::kOk);
  std::array<ScalarCtrl, W> one;
  for (int l = 0; l < W; ++l) ASSERT_EQ(one[l].init(cfg[l], 1e-5), InitStatus::kOk);
  int nonfinite = 0, saturated = 0;
  for (int k = 0; k < samples; ++k) {
    L e;
    for (int l = 0; l < W; ++l) e.set(l, lane_error(k, l));
    const auto r = lanes.step(e);
    for (int l = 0; l < W; ++l) {
      const auto s = one[l].step(e[l]);
      ASSERT_TRUE(same_bits(r.u[l], s.u)) << "k=" << k << " lane " << l;
      ASSERT_TRUE(same_bits(r.s[l], s.s)) << "k=" << k << " lane " << l;
      ASSERT_TRUE(same_bits(r.w[l], s.w)) << "k=" << k << " lane " << l;
      ASSERT_EQ(r.status[l], s.status) << "k=" << k << " lane " << l;
      nonfinite += s.status == smlc::StepStatus::kNonFiniteInput;
      saturated += s.status == smlc::StepStatus::kSaturated;
    }
  }
  // The paths this test is for must have been taken.
  EXPECT_GT(nonfinite, 0);
  if (cfg[0].u_limit_a > 0) {
    EXPECT_GT(saturated, 0);
  }
}

TEST(Lanes, HelpersMatchScalarBitForBit) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::array<double, W> xs = {0.0, -0.0, 1.5, -2.5, inf, -inf, nan, 1e-310};
  L x;
  for (int l = 0; l < W; ++l) x.set(l, xs[l]);
  const L sg = smlc::lanes::sign(x), sat = smlc::lanes::saturate_unit(x), ab = smlc::lanes::abs(x);
  const auto fin = smlc::lanes::is_finite(x);
  for (int l = 0; l < W; ++l) {
    EXPECT_TRUE(same_bits(sg[l], smlc::lanes::sign(xs[l]))) << l;
    EXPECT_TRUE(same_bits(sat[l], smlc::lanes::saturate_unit(xs[l]))) << l;
    EXPECT_TRUE(same_bits(ab[l], smlc::lanes::abs(xs[l]))) << l;
    EXPECT_EQ(fin[l], smlc::lanes::is_finite(xs[l])) << l;
  }
  EXPECT_TRUE(same_bits(L(-0.0)[3], -0.0)) << "broadcast keeps the sign of zero";
  EXPECT_TRUE(smlc::lanes::any(fin) && !smlc::lanes::all(fin));
}

TEST(Lanes, SmlcPerLaneGainsMatchScalar) {
  std::array<SmlcConfig, W> cfg;
  for (int l = 0; l < W; ++l) {
    cfg[l] = base_config();
    cfg[l].K *= 1.0 + 0.1 * l;
    cfg[l].Lambda *= 1.0 + 0.05 * l;
    cfg[l].Gamma = l % 2 ? 1e5 : 0.0;
    cfg[l].Q = l == 2 ? 1e-5 : 0.0;
    cfg[l].KL = l == 3 ? 0.0 : cfg[l].KL * (1.0 + 0.2 * l);  // lane 3 does not learn
    cfg[l].leakage_per_s = l == 6 ? 3.0 : 0.0;               // lane 6 leaks
  }
  expect_lanes_match(cfg, 6000);
}

TEST(Lanes, SmlcWithLimitLeadAndBoundaryLayerMatchesScalar) {
  std::array<SmlcConfig, W> cfg;
  for (int l = 0; l < W; ++l) {
    cfg[l] = base_config();
    cfg[l].u_limit_a = 0.004 + 0.002 * l;  // binds during the large excursions
    cfg[l].lead_samples = 15;
    cfg[l].boundary_layer = 50.0 * (1 + l);
    cfg[l].Q = 2e-5;
  }
  expect_lanes_match(cfg, 6000);
}

// step_fixed<K, kPlain>() of a lane controller against step() of a twin set up alike, sample for
// sample, with NaN/inf dropouts in some lanes: both the all-finite path and the mixed one.
template <int K, bool kPlain>
void expect_fixed_matches_step(const std::array<SmlcConfig, W>& cfg, int samples) {
  smlc::SlidingModeLearningController<L> fixed, twin;
  ASSERT_EQ(fixed.init_lanes(cfg, 1e-5), InitStatus::kOk);
  ASSERT_EQ(twin.init_lanes(cfg, 1e-5), InitStatus::kOk);
  ASSERT_EQ(fixed.fixed_active(), K);
  ASSERT_EQ(fixed.plain_law(), kPlain);
  int all_finite = 0, mixed = 0;
  for (int k = 0; k < samples; ++k) {
    L e;
    int finite = 0;
    for (int l = 0; l < W; ++l) {
      e.set(l, lane_error(k, l));
      finite += std::isfinite(e[l]) ? 1 : 0;
    }
    all_finite += finite == W;
    mixed += finite > 0 && finite < W;
    const auto r = fixed.template step_fixed<K, kPlain>(e);
    const auto t = twin.step(e);
    for (int l = 0; l < W; ++l) {
      ASSERT_TRUE(same_bits(r.u[l], t.u[l])) << "K=" << K << " k=" << k << " lane " << l;
      ASSERT_TRUE(same_bits(r.s[l], t.s[l])) << "K=" << K << " k=" << k << " lane " << l;
      ASSERT_TRUE(same_bits(r.w[l], t.w[l])) << "K=" << K << " k=" << k << " lane " << l;
      ASSERT_EQ(r.status[l], t.status[l]) << "K=" << K << " k=" << k << " lane " << l;
    }
  }
  const auto c = fixed.coefficients(), d = twin.coefficients();
  for (std::size_t i = 0; i < c.size(); ++i) {
    for (int l = 0; l < W; ++l) ASSERT_TRUE(same_bits(c[i][l], d[i][l])) << i << " lane " << l;
  }
  EXPECT_GT(all_finite, 0);  // the paths this test is for must have been taken
  EXPECT_GT(mixed, 0);
}

template <bool kPlain>
void expect_fixed_matches_step(const std::array<SmlcConfig, W>& cfg, int k, int samples) {
  switch (k) {
    case 2:
      return expect_fixed_matches_step<2, kPlain>(cfg, samples);
    case 4:
      return expect_fixed_matches_step<4, kPlain>(cfg, samples);
    case 5:
      return expect_fixed_matches_step<5, kPlain>(cfg, samples);
    case 8:
      return expect_fixed_matches_step<8, kPlain>(cfg, samples);
    default:
      FAIL() << "no case for K = " << k;
  }
}

TEST(Lanes, SmlcStepFixedMatchesStep) {
  // sp/h = 0 (Dirac), 1.5 (the paper's), 3 and 6: 2, 4, 5 and 8 active shape functions.
  const std::array<std::pair<double, int>, 4> spans = {{{0.0, 2}, {1.5, 4}, {3.0, 5}, {6.0, 8}}};
  for (const auto& [sp_over_h, k] : spans) {
    std::array<SmlcConfig, W> cfg;
    for (int l = 0; l < W; ++l) {
      cfg[l] = base_config();
      cfg[l].sp_s = sp_over_h * cfg[l].period_s / cfg[l].N;
      cfg[l].K *= 1.0 + 0.1 * l;
      cfg[l].KL = l == 3 ? 0.0 : cfg[l].KL * (1.0 + 0.2 * l);  // lane 3 does not learn
    }
    expect_fixed_matches_step<true>(cfg, k, 3000);
    for (SmlcConfig& c : cfg) c.u_limit_a = 0.006;  // options on: the law tests them at run time
    expect_fixed_matches_step<false>(cfg, k, 3000);
  }
}

// The lane step called from inside a target_clones function, as the batched loop calls it
// (src/batch/lane_loop_body.hpp: AVX-512, AVX2 and baseline clones, flattened): lane l against
// the scalar kernel, with NaN dropouts in some lanes only, so that the out-of-line mixed path
// runs. That path is compiled for the baseline target; a 64-byte vector passed to it by value
// from the AVX-512 clone arrived as garbage (zmm register against stack), and every lane
// differed from the first mixed sample on. The clone that runs is the machine's (printed): the
// ABI difference exists only for the AVX-512 one.
__attribute__((target_clones("avx512f", "avx2", "default"), flatten)) void step_in_clone(
    smlc::SlidingModeLearningController<L>& c, int samples, bool fixed, double* u, double* s,
    smlc::StepStatus* status) {
  for (int k = 0; k < samples; ++k) {
    L e;
    for (int l = 0; l < W; ++l) e.set(l, lane_error(k, l));
    const auto r = fixed ? c.template step_fixed<4, true>(e) : c.step(e);
    for (int l = 0; l < W; ++l) {
      u[k * W + l] = r.u[l];
      s[k * W + l] = r.s[l];
      status[k * W + l] = r.status[l];
    }
  }
}

TEST(Lanes, SmlcStepFromAnAvx512CloneMatchesScalar) {
  std::printf("clone: %s\n", __builtin_cpu_supports("avx512f") ? "avx512f"
                             : __builtin_cpu_supports("avx2")  ? "avx2"
                                                               : "default");
  std::array<SmlcConfig, W> cfg;
  for (int l = 0; l < W; ++l) {
    cfg[l] = base_config();  // sp/h = 1.5: 4 active shape functions, the plain law
    cfg[l].K *= 1.0 + 0.1 * l;
  }
  constexpr int kSamples = 3000;
  for (const bool fixed : {false, true}) {
    smlc::SlidingModeLearningController<L> lanes;
    ASSERT_EQ(lanes.init_lanes(cfg, 1e-5), InitStatus::kOk);
    ASSERT_EQ(lanes.fixed_active(), 4);
    ASSERT_TRUE(lanes.plain_law());
    std::vector<double> u(kSamples * W), s(kSamples * W);
    std::vector<smlc::StepStatus> status(kSamples * W);
    step_in_clone(lanes, kSamples, fixed, u.data(), s.data(), status.data());
    std::array<smlc::SlidingModeLearningController<double>, W> one;
    for (int l = 0; l < W; ++l) ASSERT_EQ(one[l].init(cfg[l], 1e-5), InitStatus::kOk);
    int mixed = 0;
    for (int k = 0; k < kSamples; ++k) {
      int finite = 0;
      for (int l = 0; l < W; ++l) {
        const double e = lane_error(k, l);
        finite += std::isfinite(e) ? 1 : 0;
        const auto r = one[l].step(e);
        const std::size_t i = static_cast<std::size_t>(k * W + l);
        ASSERT_TRUE(same_bits(u[i], r.u)) << "step_fixed " << fixed << " k=" << k << " lane " << l;
        ASSERT_TRUE(same_bits(s[i], r.s)) << "step_fixed " << fixed << " k=" << k << " lane " << l;
        ASSERT_EQ(status[i], r.status) << "step_fixed " << fixed << " k=" << k << " lane " << l;
      }
      mixed += finite > 0 && finite < W;
    }
    EXPECT_GT(mixed, 0);  // the mixed path must have run
  }
}

TEST(Lanes, PidMatchesScalar) {
  std::array<smlc::PidConfig, W> cfg;
  for (int l = 0; l < W; ++l) cfg[l] = {2e-5 * (1 + 0.1 * l), 2000.0, l % 2 ? 1e4 : 0.0, 0.005};
  expect_lanes_match(cfg, 4000);
}

// init(..., table_from): the z table copied from a controller on the same table gives the same
// bits as computing it; one that differs in the table's inputs (here sp) is not copied.
TEST(Lanes, ZTableCopiedFromAnotherControllerGivesTheSameBits) {
  std::array<SmlcConfig, W> cfg;
  for (int l = 0; l < W; ++l) {
    cfg[l] = base_config();
    cfg[l].KL *= 1.0 + 0.2 * l;
  }
  smlc::SlidingModeLearningController<L> source, own, copied, other;
  SmlcConfig wider = base_config();
  wider.sp_s *= 2.0;  // another window: 5 active shape functions instead of 4
  ASSERT_EQ(source.init(wider, 1e-5), InitStatus::kOk);
  ASSERT_TRUE(source.uses_table());
  ASSERT_FALSE(smlc::SlidingModeLearningController<L>::same_table(wider, cfg[0]));
  // A source on another table is ignored: `other` computes its own.
  ASSERT_EQ(other.init_lanes(cfg, 1e-5, &source), InitStatus::kOk);
  ASSERT_EQ(source.init_lanes(cfg, 1e-5), InitStatus::kOk);
  ASSERT_EQ(own.init_lanes(cfg, 1e-5), InitStatus::kOk);
  ASSERT_EQ(copied.init_lanes(cfg, 1e-5, &source), InitStatus::kOk);
  for (auto* c : {&own, &copied, &other}) {
    ASSERT_TRUE(c->uses_table());
    ASSERT_EQ(c->fixed_active(), 4);
  }
  for (int k = 0; k < 3000; ++k) {
    L e;
    for (int l = 0; l < W; ++l) e.set(l, lane_error(k, l));
    const auto a = own.step(e);
    const auto b = copied.step(e);
    const auto c = other.step(e);
    for (int l = 0; l < W; ++l) {
      ASSERT_TRUE(same_bits(a.u[l], b.u[l])) << "k=" << k << " lane " << l;
      ASSERT_TRUE(same_bits(a.u[l], c.u[l])) << "k=" << k << " lane " << l;
    }
  }
}

TEST(Lanes, InitLanesRefusesMixedStructure) {
  std::array<SmlcConfig, W> cfg;
  cfg.fill(base_config());
  cfg[4].N = 30;
  smlc::SlidingModeLearningController<L> c;
  EXPECT_EQ(c.init_lanes(cfg, 1e-5), InitStatus::kBadOption);
  cfg[4] = base_config();
  cfg[2].KL = -1.0;
  EXPECT_EQ(c.init_lanes(cfg, 1e-5), InitStatus::kBadGain);
  EXPECT_EQ(c.init_lanes(std::span<const SmlcConfig>(cfg.data(), 3), 1e-5), InitStatus::kBadOption);
}

TEST(Lanes, LtiStepperPerLaneMatrices) {
  // Two different 3-state systems in alternate lanes.
  Eigen::Matrix3d a0, a1;
  a0 << 0.9, 0.1, 0.0, -0.2, 0.8, 0.05, 0.0, 0.3, 0.7;
  a1 << 0.5, -0.1, 0.2, 0.1, 0.95, 0.0, -0.3, 0.0, 0.6;
  Eigen::Vector3d b0(1.0, 0.5, -0.25), b1(0.1, -0.2, 0.3);
  Eigen::RowVector3d c0(1.0, -1.0, 0.5), c1(0.3, 0.3, 0.3);
  Eigen::Matrix<double, 1, 1> d;
  d << 0.0;
  struct Pack {
    std::array<const Eigen::MatrixXd*, W> m;
    [[nodiscard]] Eigen::Index rows() const { return m[0]->rows(); }
    [[nodiscard]] Eigen::Index cols() const { return m[0]->cols(); }
    L operator()(Eigen::Index i, Eigen::Index j) const {
      L x;
      for (int l = 0; l < W; ++l) x.set(l, (*m[l])(i, j));
      return x;
    }
  };
  const Eigen::MatrixXd A[2] = {a0, a1}, B[2] = {b0, b1}, C[2] = {c0, c1}, D = d;
  Pack pa, pb, pc, pd;
  for (int l = 0; l < W; ++l) {
    pa.m[l] = &A[l % 2];
    pb.m[l] = &B[l % 2];
    pc.m[l] = &C[l % 2];
    pd.m[l] = &D;
  }
  smlc::DiscreteLtiStepper<L, 16, 1, 1> lanes;
  ASSERT_TRUE(lanes.init(pa, pb, pc, pd));
  std::array<smlc::DiscreteLtiStepper<double, 16, 1, 1>, W> one;
  for (int l = 0; l < W; ++l) ASSERT_TRUE(one[l].init(A[l % 2], B[l % 2], C[l % 2], D));
  for (int k = 0; k < 500; ++k) {
    L u;
    for (int l = 0; l < W; ++l) u.set(l, std::sin(0.01 * k * (l + 1)));
    lanes.step(u);
    for (int l = 0; l < W; ++l) {
      one[l].step(u[l]);
      ASSERT_TRUE(same_bits(lanes.output_state_only(0)[l], one[l].output_state_only(0)))
          << "k=" << k << " lane " << l;
      // The output prediction the harnesses read (its C A, C B rows formed per lane at init).
      ASSERT_TRUE(same_bits(lanes.predicted_output()[l], one[l].predicted_output()))
          << "k=" << k << " lane " << l;
    }
  }
}

}  // namespace
