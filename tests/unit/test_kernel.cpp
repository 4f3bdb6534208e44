// The real-time kernel: PD equivalence to the bit, the pinned discrete-time conventions, the
// options (boundary layer, lead, leakage, saturation, period change) and non-finite input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"

namespace {

using smlc::InitStatus;
using smlc::PidConfig;
using smlc::PidController;
using smlc::SlidingModeLearningController;
using smlc::SmlcConfig;
using smlc::StepStatus;

template <typename T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// A 100 kHz controller learning a 60 Hz period (T/dt = 5000/3: a rational clock).
SmlcConfig vcm_like_config() {
  SmlcConfig c;
  c.K = 2.3e-5;
  c.Lambda = 2500.0;
  c.Gamma = 0.0;
  c.Q = 0.0;
  c.KL = 0.08;
  c.N = 25;
  c.period_s = 1.0 / 60.0;
  c.sp_s = 1.5 * c.period_s / c.N;
  return c;
}
constexpr double kDt = 1e-5;

std::vector<double> error_sequence() {
  const double dmax = std::numeric_limits<double>::max();
  const double tiny = std::numeric_limits<double>::denorm_min();
  std::vector<double> e = {0.0,  -0.0,  0.0, 1.0,  -1.0,  -0.0,   -0.0, 1e300, -1e300, 1e300,
                           dmax, -dmax, 0.0, tiny, -tiny, 1e-310, -0.0, 3.0,   3.0,    3.0};
  for (int k = 0; k < 2000; ++k) e.push_back(0.37 * std::sin(0.01 * k) - 0.2 * std::cos(0.3 * k));
  for (int k = 0; k < 50; ++k) e.push_back(k % 3 == 0 ? -0.0 : 1e-3 * k);
  return e;
}

// ---- PD equivalence (Section 3; DESIGN.md section 2): SMLC with K_L = 0, Q = 0 and the same
// K, Lambda, Gamma evaluates the same expression as the PD/PID: identical bits.
template <typename Scalar>
void expect_pd_bit_exact(double gamma) {
  SmlcConfig sc = vcm_like_config();
  sc.KL = 0.0;
  sc.Q = 0.0;
  sc.Gamma = gamma;
  PidConfig pc;
  pc.K = sc.K;
  pc.Lambda = sc.Lambda;
  pc.Gamma = gamma;
  SlidingModeLearningController<Scalar> smlc;
  PidController<Scalar> pid;
  ASSERT_EQ(smlc.init(sc, kDt), InitStatus::kOk);
  ASSERT_EQ(pid.init(pc, kDt), InitStatus::kOk);
  int k = 0;
  int nonzero_outputs = 0;
  for (double e : error_sequence()) {
    const auto a = smlc.step(static_cast<Scalar>(e));
    const auto b = pid.step(static_cast<Scalar>(e));
    ASSERT_TRUE(same_bits(a.u, b.u))
        << "k=" << k << " e=" << e << " smlc=" << a.u << " pid=" << b.u;
    ASSERT_TRUE(same_bits(a.s, b.s)) << "k=" << k;
    ASSERT_EQ(a.status, b.status) << "k=" << k;
    nonzero_outputs += a.u != Scalar(0);
    ++k;
  }
  EXPECT_GT(nonzero_outputs, 1000);  // the comparison is not between two silent controllers
}

TEST(PdEquivalence, SmlcWithoutLearningIsThePdToTheBit) { expect_pd_bit_exact<double>(0.0); }
TEST(PdEquivalence, SmlcWithoutLearningIsThePidToTheBit) { expect_pd_bit_exact<double>(4e5); }
TEST(PdEquivalence, FloatToo) { expect_pd_bit_exact<float>(0.0); }

TEST(PdEquivalence, NegativeZeroErrorGivesTheSameSignedZero) {
  SmlcConfig sc = vcm_like_config();
  sc.KL = 0;
  PidController<double> pid;
  ASSERT_EQ(pid.init({sc.K, sc.Lambda, 0.0, 0.0}, kDt), InitStatus::kOk);
  SlidingModeLearningController<double> smlc;
  ASSERT_EQ(smlc.init(sc, kDt), InitStatus::kOk);
  const auto a = smlc.step(-0.0);
  const auto b = pid.step(-0.0);
  EXPECT_TRUE(same_bits(a.u, b.u));
  EXPECT_EQ(std::signbit(a.u), std::signbit(b.u));
}

// ---- The pinned conventions of DESIGN.md section 2.
TEST(Conventions, SlidingVariableDerivativeAndIntegral) {
  SmlcConfig sc = vcm_like_config();
  sc.Gamma = 3e5;
  sc.KL = 0;
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
  const double fs = 1.0 / kDt;
  double e_prev = 0.0, integral = 0.0;  // e[-1] = 0; I includes the current sample
  for (double e : {0.5, 0.7, -0.2, 0.0, 1.5}) {
    integral = integral + kDt * e;
    const double s = (e - e_prev) * fs + sc.Lambda * e + sc.Gamma * integral;
    const auto r = c.step(e);
    EXPECT_TRUE(same_bits(r.s, s)) << "e=" << e;
    EXPECT_TRUE(same_bits(r.u, 0.0 - sc.K * s - 0.0 * smlc::lanes::sign(s)));
    e_prev = e;
  }
}

TEST(Conventions, FeedforwardUsesCoefficientsBeforeTheirUpdate) {
  SmlcConfig sc = vcm_like_config();
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
  for (auto& x : c.coefficients()) x = 0.01;
  std::array<int, 8> idx{};
  std::array<double, 8> z{};
  const int count = c.regressor(c.phase_fraction(), idx, z);
  double w_expected = 0.0;
  for (int a = 0; a < count; ++a) w_expected += 0.01 * z[a];
  const auto r = c.step(1.0);
  EXPECT_NEAR(r.w, w_expected, 1e-17);  // sum of <= 4 products of O(0.01): a few ulps
  // ... and then c_i <- c_i - K_L dt z_i s[k] on exactly the window's coefficients.
  for (int a = 0; a < count; ++a) {
    const double expected = 0.01 - sc.KL * kDt * z[a] * r.s;
    EXPECT_NEAR(c.coefficients()[idx[a]], expected, 1e-15 * std::abs(sc.KL * kDt * r.s));
  }
  int changed = 0;
  for (double x : c.coefficients()) changed += x != 0.01;
  int nonzero_z = 0;
  for (int a = 0; a < count; ++a) nonzero_z += z[a] != 0;
  EXPECT_EQ(changed, nonzero_z);
}

TEST(Conventions, PhaseComesFromTheIntegerSampleCount) {
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(vcm_like_config(), kDt), InitStatus::kOk);
  ASSERT_TRUE(c.clock().is_rational());
  EXPECT_EQ(c.clock().phases_per_window(), 5000u);
  EXPECT_EQ(c.clock().periods_per_window(), 3u);
  for (long k = 1; k <= 20000; ++k) {
    (void)c.step(0.0);
    // phase of sample k = (k dt mod T)/T = (3k mod 5000)/5000, exactly
    ASSERT_EQ(c.clock().residue(), static_cast<std::uint64_t>((3 * k) % 5000)) << k;
  }
}

// ---- Options
TEST(Options, BoundaryLayerReplacesSgnBySat) {
  SmlcConfig sc = vcm_like_config();
  sc.KL = 0;
  sc.Q = 0.002;
  sc.boundary_layer = 5000.0;  // um/s
  SlidingModeLearningController<double> bl, sgn;
  ASSERT_EQ(bl.init(sc, kDt), InitStatus::kOk);
  sc.boundary_layer = 0;
  ASSERT_EQ(sgn.init(sc, kDt), InitStatus::kOk);
  int inside = 0, outside = 0;
  for (double e : {0.001, 0.002, 0.5, -0.3, 0.0001, -0.0001, 0.0}) {
    const auto a = bl.step(e);
    const auto b = sgn.step(e);
    ASSERT_TRUE(same_bits(a.s, b.s));
    const double sat = std::abs(a.s) < 5000.0 ? a.s * (1.0 / 5000.0) : (a.s > 0 ? 1.0 : -1.0);
    EXPECT_TRUE(same_bits(a.u, 0.0 - sc.K * a.s - sc.Q * sat)) << e;
    EXPECT_TRUE(same_bits(b.u, 0.0 - sc.K * b.s - sc.Q * smlc::lanes::sign(b.s))) << e;
    if (std::abs(a.s) < 5000.0 && a.s != 0) {
      ++inside;
      EXPECT_NE(a.u, b.u);
    } else {
      ++outside;
    }
  }
  EXPECT_GT(inside, 0);
  EXPECT_GT(outside, 0);
}

TEST(Options, LeadPairsSWithTheRegressorLeadSamplesEarlier) {
  SmlcConfig sc = vcm_like_config();
  sc.lead_samples = 17;
  SlidingModeLearningController<double> lead, plain;
  ASSERT_EQ(lead.init(sc, kDt), InitStatus::kOk);
  sc.lead_samples = 0;
  ASSERT_EQ(plain.init(sc, kDt), InitStatus::kOk);
  const int k0 = 1234;  // zero error until then: s = 0, nothing learned
  for (int k = 0; k < k0; ++k) {
    (void)lead.step(0.0);
    (void)plain.step(0.0);
  }
  const double f_then = static_cast<double>((3 * (k0 - 17)) % 5000) / 5000.0;
  std::array<int, 8> idx{};
  std::array<double, 8> z{};
  const int count = lead.regressor(f_then, idx, z);
  const auto r = lead.step(0.25);
  (void)plain.step(0.25);
  std::vector<double> expected(25, 0.0);
  for (int a = 0; a < count; ++a) expected[idx[a]] += -(sc.KL * kDt) * z[a] * r.s;
  for (int i = 0; i < 25; ++i) {
    // One product chain per coefficient; the regressor was given the phase as a quotient, the
    // table as residue * (1/P): a few ulps apart.
    EXPECT_NEAR(lead.coefficients()[i], expected[i], 1e-13 * std::abs(sc.KL * kDt * r.s)) << i;
  }
  // The lead moved the update: the plain law touched other coefficients.
  bool differs = false;
  for (int i = 0; i < 25; ++i) differs |= lead.coefficients()[i] != plain.coefficients()[i];
  EXPECT_TRUE(differs);
}

TEST(Options, LeakageDecaysTheCoefficientsAtTheMeanRate) {
  SmlcConfig sc = vcm_like_config();
  sc.KL = 0.0;
  sc.sp_s = 0.0;  // Dirac kernel: sum_k z_i(t_k) over a period = h/dt when knots are samples
  sc.N = 50;
  sc.period_s = 0.01;  // h = 200 samples
  sc.leakage_per_s = 30.0;
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
  for (auto& x : c.coefficients()) x = 1.0;
  for (int k = 0; k < 1000; ++k) (void)c.step(0.0);  // one period
  // prod_k (1 - sigma dt N z_k) with sum_k z_k = h/dt: exp(-sigma T) to second order; the
  // neglected term is bounded by (sigma dt N)^2 sum z_k^2 / 2 <= sigma T * sigma dt N / 2
  // = 2.25e-3.
  const double expected = std::exp(-sc.leakage_per_s * sc.period_s);
  for (double x : c.coefficients()) EXPECT_NEAR(x, expected, 2.25e-3 * expected);
  for (double x : c.coefficients()) EXPECT_LT(x, 0.8);  // it did decay (exp(-0.3) = 0.74)
}

TEST(Options, SaturationFreezesIntegralAndLearning) {
  SmlcConfig sc = vcm_like_config();
  sc.Gamma = 1e5;
  sc.u_limit_a = 1e-3;
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
  // Small errors: not saturated, learning and integral move.
  for (int k = 0; k < 100; ++k) ASSERT_EQ(c.step(1e-4 * std::sin(0.1 * k)).status, StepStatus::kOk);
  const std::vector<double> before(c.coefficients().begin(), c.coefficients().end());
  const double integral_before = c.surface().integral;
  // A large error saturates: u clamped, status kSaturated, coefficients and integral frozen.
  for (int k = 0; k < 50; ++k) {
    const auto r = c.step(k % 2 ? 50.0 : -50.0);
    ASSERT_EQ(r.status, StepStatus::kSaturated);
    EXPECT_EQ(std::abs(r.u), 1e-3);
  }
  EXPECT_EQ(std::memcmp(before.data(), c.coefficients().data(), c.coefficients().size_bytes()), 0);
  EXPECT_TRUE(same_bits(integral_before, c.surface().integral));
  // Back below the limit: learning resumes.
  for (int k = 0; k < 20; ++k) (void)c.step(0.0);
  ASSERT_EQ(c.step(1e-4).status, StepStatus::kOk);
  EXPECT_NE(std::memcmp(before.data(), c.coefficients().data(), c.coefficients().size_bytes()), 0);
}

TEST(Options, ChangePeriodCarriesCoefficientsAndKeepsPhaseContinuous) {
  for (auto norm : {smlc::KernelNormalization::kUnitArea, smlc::KernelNormalization::kPeakOne}) {
    SmlcConfig sc = vcm_like_config();
    sc.kernel_normalization = norm;
    SlidingModeLearningController<double> c;
    ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
    for (int k = 0; k < 4321; ++k) (void)c.step(0.1 * std::sin(2 * M_PI * 60 * k * kDt));
    const std::vector<double> coeff(c.coefficients().begin(), c.coefficients().end());
    const double f_before = c.phase_fraction();
    std::array<int, 8> idx{};
    std::array<double, 8> z{};
    int count = c.regressor(f_before, idx, z);
    double w_before = 0;
    for (int a = 0; a < count; ++a) w_before += coeff[idx[a]] * z[a];

    const double t2 = 1.0 / 61.3;
    EXPECT_FALSE(c.change_period(-1.0));
    EXPECT_FALSE(c.change_period(std::nan("")));
    EXPECT_FALSE(c.change_period(24 * kDt));  // h = T/N < dt
    EXPECT_EQ(c.config().period_s, sc.period_s);
    ASSERT_TRUE(c.change_period(t2));
    EXPECT_EQ(c.config().period_s, t2);
    EXPECT_NEAR(c.config().sp_s / (t2 / sc.N), 1.5, 1e-12);  // sp keeps its ratio to h
    EXPECT_EQ(std::memcmp(coeff.data(), c.coefficients().data(), c.coefficients().size_bytes()), 0);
    EXPECT_NEAR(c.phase_fraction(), f_before, 1e-15);  // 64-bit fixed point of r/P
    count = c.regressor(c.phase_fraction(), idx, z);
    double w_after = 0;
    for (int a = 0; a < count; ++a) w_after += coeff[idx[a]] * z[a];
    EXPECT_NEAR(w_after, w_before, 1e-12 * std::abs(w_before) + 1e-18);  // w~ continuous
    // From now on the phase advances by dt/T2 per sample.
    const auto r = c.step(0.0);
    EXPECT_NEAR(r.w, w_before, 1e-12 * std::abs(w_before) + 1e-18);
    for (int k = 0; k < 999; ++k) (void)c.step(0.0);
    double expected = f_before + 1000 * kDt / t2;
    expected -= std::floor(expected);
    EXPECT_NEAR(c.phase_fraction(), expected, 1e-12);
  }
}

// ---- Non-finite measurement (DESIGN.md section 4)
TEST(NonFinite, StateFrozenPhaseAdvancesSafeOutput) {
  SmlcConfig sc = vcm_like_config();
  sc.Gamma = 2e5;
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
  double last_u = 0, last_w = 0;
  for (int k = 0; k < 3000; ++k) {
    const auto r = c.step(0.2 * std::sin(2 * M_PI * 60 * k * kDt));
    last_u = r.u;
    last_w = r.w;
  }
  const double held_feedback = last_u - last_w;
  const std::vector<double> coeff(c.coefficients().begin(), c.coefficients().end());
  const auto surface = c.surface();
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity(), -std::nan("")}) {
    const std::uint64_t residue = c.clock().residue();
    std::array<int, 8> idx{};
    std::array<double, 8> z{};
    const int count = c.regressor(c.phase_fraction(), idx, z);
    double w = 0;
    for (int a = 0; a < count; ++a) w = w + coeff[idx[a]] * z[a];
    const auto r = c.step(bad);
    EXPECT_EQ(r.status, StepStatus::kNonFiniteInput);
    EXPECT_EQ(c.clock().residue(), (residue + 3) % 5000);  // phase and time advance
    EXPECT_NEAR(r.w, w, 1e-15);  // the learned feedforward at the current phase
    EXPECT_TRUE(same_bits(r.u, r.w + held_feedback));  // ... plus the held feedback
    EXPECT_TRUE(std::isfinite(r.u));
    EXPECT_EQ(std::memcmp(coeff.data(), c.coefficients().data(), c.coefficients().size_bytes()), 0);
    EXPECT_TRUE(same_bits(c.surface().integral, surface.integral));
    EXPECT_TRUE(same_bits(c.surface().e_prev, surface.e_prev));
  }
  // The first good sample restarts the derivative from itself: de = 0 there.
  const double e1 = 0.05, e2 = 0.07;
  const auto r1 = c.step(e1);
  EXPECT_EQ(r1.status, StepStatus::kOk);
  const double i1 = surface.integral + kDt * e1;
  EXPECT_TRUE(same_bits(r1.s, 0.0 + sc.Lambda * e1 + sc.Gamma * i1));
  const auto r2 = c.step(e2);
  const double i2 = i1 + kDt * e2;
  EXPECT_TRUE(same_bits(r2.s, (e2 - e1) * (1.0 / kDt) + sc.Lambda * e2 + sc.Gamma * i2));
}

TEST(NonFinite, SafeOutputRespectsTheActuatorLimit) {
  SmlcConfig sc = vcm_like_config();
  sc.u_limit_a = 0.01;
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(sc, kDt), InitStatus::kOk);
  for (auto& x : c.coefficients()) x = 0.009;  // w~ = 0.009 A
  const auto sat = c.step(-1.0);               // feedback +K s large: clamps at +0.01
  ASSERT_EQ(sat.status, StepStatus::kSaturated);
  const auto r = c.step(std::nan(""));
  EXPECT_EQ(r.status, StepStatus::kNonFiniteInput);
  EXPECT_LE(std::abs(r.u), 0.01);
}

TEST(NonFinite, PidHoldsItsOutput) {
  PidController<double> pid;
  ASSERT_EQ(pid.init({1e-5, 2000.0, 1e5, 0.0}, kDt), InitStatus::kOk);
  const auto a = pid.step(0.3);
  const auto surface = pid.surface();
  const auto b = pid.step(std::nan(""));
  EXPECT_EQ(b.status, StepStatus::kNonFiniteInput);
  EXPECT_TRUE(same_bits(a.u, b.u));
  EXPECT_TRUE(same_bits(surface.integral, pid.surface().integral));
  EXPECT_TRUE(same_bits(surface.e_prev, pid.surface().e_prev));
}

// ---- Vector form (Eqs. 1-10 with diagonal gains): each degree of freedom is the scalar law.
TEST(VectorForm, EachDofIsTheScalarController) {
  SmlcConfig sc = vcm_like_config();
  SlidingModeLearningController<double, 2> two;
  SlidingModeLearningController<double> a, b;
  ASSERT_EQ(two.init(sc, kDt), InitStatus::kOk);
  ASSERT_EQ(a.init(sc, kDt), InitStatus::kOk);
  ASSERT_EQ(b.init(sc, kDt), InitStatus::kOk);
  for (int k = 0; k < 5000; ++k) {
    const std::array<double, 2> e{0.1 * std::sin(0.004 * k), -0.3 * std::cos(0.011 * k)};
    std::array<double, 2> u{};
    ASSERT_EQ(two.step(e, u), StepStatus::kOk);
    const auto ra = a.step(e[0]);
    const auto rb = b.step(e[1]);
    ASSERT_TRUE(same_bits(u[0], ra.u)) << k;
    ASSERT_TRUE(same_bits(u[1], rb.u)) << k;
  }
}

// ---- init() refuses bad configurations and leaves the controller unchanged.
TEST(Init, RefusesAndLeavesUnchanged) {
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(vcm_like_config(), kDt), InitStatus::kOk);
  (void)c.step(0.4);
  const std::vector<double> coeff(c.coefficients().begin(), c.coefficients().end());
  SmlcConfig bad = vcm_like_config();
  bad.N = 1;
  EXPECT_EQ(c.init(bad, kDt), InitStatus::kBadBasis);
  bad = vcm_like_config();
  bad.N = 2000;  // h < dt
  EXPECT_EQ(c.init(bad, kDt), InitStatus::kBadBasis);
  bad.allow_undersampled_basis = true;
  bad.K = -1;
  EXPECT_EQ(c.init(bad, kDt), InitStatus::kBadGain);
  bad = vcm_like_config();
  bad.sp_s = 0;
  bad.kernel_normalization = smlc::KernelNormalization::kPeakOne;
  EXPECT_EQ(c.init(bad, kDt), InitStatus::kBadSpan);
  EXPECT_EQ(c.init(vcm_like_config(), 0.0), InitStatus::kBadSampleTime);
  EXPECT_EQ(c.config().N, 25);
  EXPECT_EQ(std::memcmp(coeff.data(), c.coefficients().data(), c.coefficients().size_bytes()), 0);
}

}  // namespace

namespace {

TEST(LtiStepper, RefusesMismatchedShapesAndStepsASingleInput) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(2, 2);
  Eigen::MatrixXd b(2, 1), c(1, 2), d(1, 1), d_bad(1, 2);
  b << 1.0, 2.0;
  c << 1.0, 0.0;
  d << 0.5;
  d_bad << 0.0, 0.0;
  smlc::DiscreteLtiStepper<double, 4, 2, 2> lti;
  EXPECT_FALSE(lti.init(a, b, c, d_bad));
  EXPECT_FALSE(lti.init(Eigen::MatrixXd::Identity(2, 3), b, c, d));
  ASSERT_TRUE(lti.init(a, b, c, d));
  lti.step(3.0);
  EXPECT_EQ(lti.state()[0], 3.0);
  EXPECT_EQ(lti.state()[1], 6.0);
  const double u = 1.0;
  EXPECT_EQ(lti.output(0, &u), 3.5);  // C x + D u
}

// The table path runs code compiled for 1..8 active shape functions, with a contiguous and a
// wrapping window, and the run-time count beyond 8: for every count, for N smaller than the
// window (indices wrapping twice), with the lead, leakage and a limit, the table controller
// gives the closed form's bits (the closed form runs the run-time path), sample for sample.
TEST(Window, EveryActiveCountGivesTheClosedFormBits) {
  for (int n : {3, 25}) {
    for (double sp_over_h : {0.0, 0.5, 1.5, 3.0, 3.5, 4.5, 6.0, 7.5, 9.0}) {
      if (sp_over_h > n) continue;  // sp <= T (check_config)
      for (int lead : {0, 5}) {
        smlc::SmlcConfig cfg;
        cfg.K = 2e-5;
        cfg.Lambda = 2000.0;
        cfg.Q = 1e-4;
        cfg.KL = 0.05;
        cfg.N = n;
        cfg.period_s = 1.0 / 60.0;
        cfg.sp_s = sp_over_h * cfg.period_s / n;
        cfg.lead_samples = lead;
        cfg.leakage_per_s = 3.0;
        cfg.u_limit_a = 0.5;
        smlc::SlidingModeLearningController<double> table, closed;
        ASSERT_EQ(table.init(cfg, 1e-5), smlc::InitStatus::kOk);
        cfg.max_table_entries = 0;
        ASSERT_EQ(closed.init(cfg, 1e-5), smlc::InitStatus::kOk);
        ASSERT_TRUE(table.uses_table());
        ASSERT_FALSE(closed.uses_table());
        for (int k = 0; k < 3000; ++k) {
          const double e = 30.0 * std::sin(0.003 * k) + 3.0 * std::cos(0.0173 * k);
          const auto a = table.step(e);
          const auto b = closed.step(e);
          ASSERT_EQ(std::memcmp(&a.u, &b.u, sizeof a.u), 0)
              << "N=" << n << " sp/h=" << sp_over_h << " lead=" << lead << " k=" << k;
          ASSERT_EQ(a.status, b.status) << "k=" << k;
        }
        ASSERT_EQ(std::memcmp(table.coefficients().data(), closed.coefficients().data(),
                              table.coefficients().size_bytes()),
                  0)
            << "N=" << n << " sp/h=" << sp_over_h << " active " << table.active_count();
      }
    }
  }
}

}  // namespace
