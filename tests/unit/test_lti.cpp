// Closed-form checks of the LTI toolkit: exact ZOH, Pade coefficients, interconnections,
// Tustin and matched discretisation, exact input delay, zeros, DC gain, margins.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>

#include "smlc/lti/lti.hpp"
#include "unit/test_lti_helpers.hpp"

using namespace smlc;
using cd = std::complex<double>;

namespace {
constexpr double kEps = std::numeric_limits<double>::epsilon();
Vector vec(std::initializer_list<double> v) {
  Vector x(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double d : v) x(i++) = d;
  return x;
}
double rel(cd a, cd b) { return std::abs(a - b) / std::abs(b); }
}  // namespace

TEST(Zoh, RigidBodyIsExact) {
  // ZOH of k/s^2: Ad = [[1, T],[0, 1]], Bd = [k T^2/2; k T] (the series of e^{AT} ends at A^1).
  const double k = 1.3e8;
  for (double t : {1e-5, 1e-3, 1.0 / 11000.0}) {
    Matrix a(2, 2);
    a << 0, 1, 0, 0;
    Matrix b(2, 1);
    b << 0, k;
    Matrix c(1, 2);
    c << 1, 0;
    const StateSpace d = c2d(ss(a, b, c, Matrix::Zero(1, 1)), t);
    // Tolerance: a few roundings (the Pade of a nilpotent matrix is exact in exact arithmetic;
    // the power-of-two balancing is exact): 4 eps relative to each entry.
    EXPECT_NEAR(d.A()(0, 0), 1.0, 4 * kEps);
    EXPECT_NEAR(d.A()(0, 1), t, 4 * kEps * t);
    EXPECT_NEAR(d.A()(1, 0), 0.0, 4 * kEps);
    EXPECT_NEAR(d.A()(1, 1), 1.0, 4 * kEps);
    EXPECT_NEAR(d.B()(0, 0), k * t * t / 2, 4 * kEps * k * t * t / 2);
    EXPECT_NEAR(d.B()(1, 0), k * t, 4 * kEps * k * t);
    EXPECT_EQ(d.dt(), t);
  }
}

TEST(Zoh, FirstOrderMatchesClosedForm) {
  // a/(s + a): Ad = e^{-aT}, Bd = (1 - e^{-aT}) (C = a, B = 1 realisation: Bd = (1-e^{-aT})/a).
  const double a = 300.0;
  const double t = 1e-3;
  const StateSpace d = c2d(ss(Matrix::Constant(1, 1, -a), Matrix::Constant(1, 1, 1.0),
                              Matrix::Constant(1, 1, a), Matrix::Zero(1, 1)),
                           t);
  // Tolerance: expm's Pade + squaring on a scalar, ~10 roundings.
  EXPECT_NEAR(d.A()(0, 0), std::exp(-a * t), 10 * kEps);
  EXPECT_NEAR(d.B()(0, 0), -std::expm1(-a * t) / a, 10 * kEps * (1.0 / a));
}

namespace {
// (2n - k)! n! / ((2n)! k! (n - k)!) from factorials in long double.
long double fact(int n) {
  long double r = 1;
  for (int i = 2; i <= n; ++i) r *= i;
  return r;
}
}  // namespace

TEST(Pade, CoefficientsFollowTheFactorialFormula) {
  const double td = 88e-6;
  for (int n = 1; n <= 10; ++n) {
    const TransferFunction p = pade(td, n);
    ASSERT_EQ(p.num().size(), n + 1);
    ASSERT_EQ(p.den().size(), n + 1);
    const long double cn = fact(n) * fact(n) / (fact(2 * n) * fact(n));  // k = n
    for (int k = 0; k <= n; ++k) {
      const long double ck = fact(2 * n - k) * fact(n) / (fact(2 * n) * fact(k) * fact(n - k));
      // Coefficient of s^k, divided by that of s^n (monic denominator).
      const long double expect = ck * std::pow(static_cast<long double>(td), k - n) / cn;
      const double sign = (k % 2 == 0) ? 1.0 : -1.0;
      // Tolerance: the recurrence for c_k and the power of td round about 2n times: 1e-14.
      EXPECT_NEAR(p.den()(n - k), static_cast<double>(expect), 1e-14 * static_cast<double>(expect))
          << "order " << n << " k " << k;
      EXPECT_NEAR(p.num()(n - k), sign * static_cast<double>(expect),
                  1e-14 * static_cast<double>(expect))
          << "order " << n << " k " << k;
    }
    EXPECT_EQ(p.den()(0), 1.0);
  }
}

TEST(Pade, IsAllPassAndApproximatesTheDelay) {
  const double td = 88e-6;
  for (int n = 1; n <= 10; ++n) {
    const StateSpace p = pade_ss(td, n);
    const Vector f = vec({10.0, 100.0, 1000.0});
    const ComplexVector g = frequency_response(p, f);
    long double cfn = fact(n) * fact(n) / (fact(2 * n) * fact(2 * n + 1));
    for (Eigen::Index i = 0; i < f.size(); ++i) {
      const double x = 2 * M_PI * f(i) * td;
      // All-pass: |num(jw)| = |den(jw)|; tolerance 1e-13 (a Hessenberg solve on 10 states).
      EXPECT_NEAR(std::abs(g(i)), 1.0, 1e-13);
      // Error of the [n/n] approximant of e^{-x}: (n!)^2/((2n)!(2n+1)!) x^{2n+1} to leading
      // order; allow 1.5x that (next-order terms) plus 1e-13 of rounding.
      const double bound = 1.5 * static_cast<double>(cfn) * std::pow(x, 2 * n + 1) + 1e-13;
      EXPECT_LE(std::abs(g(i) - std::polar(1.0, -x)), bound) << "order " << n << " f " << f(i);
    }
  }
}

TEST(Interconnect, TransferFunctionsByHand) {
  const TransferFunction g1 = tf(vec({1}), vec({1, 1}));  // 1/(s+1)
  const TransferFunction g2 = tf(vec({2}), vec({1, 3}));  // 2/(s+3)
  const TransferFunction s12 = series(g1, g2);            // 2/(s^2+4s+3)
  EXPECT_EQ(s12.num(), vec({2}));
  EXPECT_EQ(s12.den(), vec({1, 4, 3}));
  const TransferFunction p12 = parallel(g1, g2);  // (3s+5)/(s^2+4s+3)
  EXPECT_EQ(p12.num(), vec({3, 5}));
  EXPECT_EQ(p12.den(), vec({1, 4, 3}));
  const TransferFunction f = feedback(tf(vec({1}), vec({1, 0})), tf(vec({2}), vec({1})));
  EXPECT_EQ(f.num(), vec({1}));  // 1/s with 2 in feedback: 1/(s+2)
  EXPECT_EQ(f.den(), vec({1, 2}));
  const TransferFunction fp = feedback(tf(vec({1}), vec({1, 0})), tf(vec({2}), vec({1})), +1);
  EXPECT_EQ(fp.den(), vec({1, -2}));
}

TEST(Interconnect, StateSpaceAgreesWithTheHandComputedForms) {
  const StateSpace g1 = ss(tf(vec({1}), vec({1, 1})));
  const StateSpace g2 = ss(tf(vec({2}), vec({1, 3})));
  const Vector f = vec({0.01, 0.3, 2.0, 40.0});
  const ComplexVector s = frequency_response(series(g1, g2), f);
  const ComplexVector p = frequency_response(parallel(g1, g2), f);
  const ComplexVector fb = frequency_response(feedback(g1, g2), f);
  const ComplexVector fk = frequency_response(feedback(g1, 4.0), f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const cd x(0, 2 * M_PI * f(i));
    // Tolerance 1e-14: a 2-state solve, a few roundings.
    EXPECT_LT(rel(s(i), 2.0 / ((x + 1.0) * (x + 3.0))), 1e-14);
    EXPECT_LT(rel(p(i), (3.0 * x + 5.0) / ((x + 1.0) * (x + 3.0))), 1e-14);
    // G/(1+GH) = (s+3)/((s+1)(s+3)+2)
    EXPECT_LT(rel(fb(i), (x + 3.0) / ((x + 1.0) * (x + 3.0) + 2.0)), 1e-14);
    EXPECT_LT(rel(fk(i), 1.0 / (x + 5.0)), 1e-14);
  }
  // Static algebraic loop: 2 with 3 in negative feedback = 2/7; positive: 2/(1-6) = -0.4.
  EXPECT_NEAR(feedback(gain(2.0), gain(3.0)).D()(0, 0), 2.0 / 7.0, kEps);
  EXPECT_NEAR(feedback(gain(2.0), gain(3.0), +1).D()(0, 0), -0.4, 2 * kEps);
}

TEST(Interconnect, MimoFeedbackWithFeedthrough) {
  // 2x2 static plant K = [[1,2],[0,1]] with identity feedback: (I + K)^-1 K.
  Matrix k(2, 2);
  k << 1, 2, 0, 1;
  const StateSpace sk(Matrix::Zero(0, 0), Matrix::Zero(0, 2), Matrix::Zero(2, 0), k);
  const StateSpace si(Matrix::Zero(0, 0), Matrix::Zero(0, 2), Matrix::Zero(2, 0),
                      Matrix::Identity(2, 2));
  const Matrix expect = (Matrix::Identity(2, 2) + k).inverse() * k;  // [[0.5, 0.5],[0, 0.5]]
  EXPECT_TRUE(feedback(sk, si).D().isApprox(expect, 1e-15));
}

TEST(Convert, TfSsRoundTrip) {
  const TransferFunction g = tf(vec({2, -3, 5}), vec({1, 4, 6, 8}));
  const TransferFunction back = tf(ss(g));
  ASSERT_EQ(back.den().size(), 4);
  // Tolerance: eigenvalues of a 3x3 companion, polynomial rebuilt from them: 1e-13 relative.
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back.den()(i), g.den()(i), 1e-13 * 8);
  ASSERT_EQ(back.num().size(), 3);  // D = 0 exactly: the leading zero is dropped
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(back.num()(i), g.num()(i), 1e-13 * 8);
  // Biproper: D = leading ratio.
  const StateSpace bp = ss(tf(vec({3, 1}), vec({2, 4})));
  EXPECT_EQ(bp.D()(0, 0), 1.5);
}

TEST(Tustin, FirstOrderClosedFormAndPrewarp) {
  // a/(s+a) with s = (2/T)(z-1)/(z+1): aT (z+1) / ((2+aT) z - (2-aT)).
  const double a = 500.0;
  const double t = 1e-3;
  const TransferFunction d = c2d(tf(vec({a}), vec({1, a})), t, C2dMethod::kTustin);
  const double n0 = a * t / (2 + a * t);
  const double p0 = (2 - a * t) / (2 + a * t);
  // Tolerance 1e-13: a 1-state solve and ss->tf via an eigenvalue.
  EXPECT_NEAR(d.num()(0) / d.den()(0), n0, 1e-13);
  EXPECT_NEAR(d.num()(1) / d.den()(0), n0, 1e-13);
  EXPECT_NEAR(d.den()(1) / d.den()(0), -p0, 1e-13);
  // Prewarp at f0: the discrete response at f0 equals the continuous one exactly.
  const StateSpace gc = ss(tf(vec({1, 0, 4e6}), vec({1, 300, 4e6})));  // a notch near 318 Hz
  const double f0 = std::sqrt(4e6) / (2 * M_PI);
  const StateSpace gd = c2d(gc, t, C2dMethod::kTustin, f0);
  const Vector ff = vec({f0, 100.0});
  const ComplexVector hd = frequency_response(gd, ff);
  const ComplexVector hc = frequency_response(gc, ff);
  EXPECT_LT(std::abs(hd(0)), 1e-12);  // the notch stays exactly at f0
  EXPECT_LT(std::abs(hc(0)), 1e-12);
  EXPECT_GT(rel(hd(1), hc(1)), 1e-4);  // elsewhere the bilinear map warps frequency
}

TEST(Matched, FirstOrderClosedForm) {
  // a/(s+a) -> K/(z - e^{-aT}) with K = 1 - e^{-aT} (DC gain matched; no zero at -1 since
  // np - nz - 1 = 0).
  const double a = 200.0;
  const double t = 1e-3;
  const TransferFunction d = c2d(tf(vec({a}), vec({1, a})), t, C2dMethod::kMatched);
  ASSERT_EQ(d.num().size(), 1);
  EXPECT_NEAR(d.num()(0), -std::expm1(-a * t), 1e-15);
  EXPECT_NEAR(d.den()(1), -std::exp(-a * t), 1e-15);
  // Second order, no zeros: one zero at z = -1.
  const TransferFunction d2 = c2d(tf(vec({6}), vec({1, 5, 6})), t, C2dMethod::kMatched);
  ASSERT_EQ(d2.num().size(), 2);
  EXPECT_NEAR(d2.num()(1) / d2.num()(0), 1.0, 1e-15);
  const StateSpace ds = c2d(ss(tf(vec({6}), vec({1, 5, 6}))), t, C2dMethod::kMatched);
  // DC matched. Tolerance: the polynomial form has den(1) = (1 - e^{-2T})(1 - e^{-3T}) ~ 6e-6,
  // a cancellation of two O(1) numbers: eps / 6e-6 ~ 4e-11 relative, so 1e-10.
  EXPECT_NEAR(dcgain(ds)(0, 0), 1.0, 1e-10);
}

TEST(Delay, SplitIntoWholeSamplesAndFraction) {
  const DelaySplit a = split_delay(88e-6, 1e-5);
  EXPECT_EQ(a.whole_samples, 8);
  EXPECT_NEAR(a.fraction_s, 8e-6, 1e-18);
  EXPECT_EQ(a.stored_inputs, 9);  // DESIGN.md section 2: 9 at 100 kHz
  const DelaySplit b = split_delay(88e-6, 1e-3);
  EXPECT_EQ(b.whole_samples, 0);
  EXPECT_EQ(b.stored_inputs, 1);                 // 1 at 1 kHz
  const DelaySplit c = split_delay(3e-5, 1e-5);  // 2.9999999999999996 samples: whole
  EXPECT_EQ(c.whole_samples, 3);
  EXPECT_EQ(c.fraction_s, 0.0);
  EXPECT_EQ(c.stored_inputs, 3);
}

TEST(Delay, ExactInputDelayOfRigidBodyStepIsClosedForm) {
  // Step into k/s^2 delayed by tau: y(t) = k (t - tau)^2 / 2 for t >= tau, exactly at samples.
  const double k = 1.3e8;
  Matrix a(2, 2);
  a << 0, 1, 0, 0;
  Matrix b(2, 1);
  b << 0, k;
  Matrix c(1, 2);
  c << 1, 0;
  const StateSpace rigid = ss(a, b, c, Matrix::Zero(1, 1));
  for (double fs : {1e5, 1e3, 11000.0, 2e5}) {
    const double t = 1.0 / fs;
    const double tau = 88e-6;
    const StateSpace d = c2d_with_input_delay(rigid, t, tau);
    EXPECT_EQ(d.nstates(), 2 + split_delay(tau, t).stored_inputs);
    const TimeResponse r = step_response(d, 60);
    for (int i = 0; i < 60; ++i) {
      const double ti = i * t;
      const double expect = ti >= tau ? k * (ti - tau) * (ti - tau) / 2 : 0.0;
      // Tolerance: the response accumulates ~i roundings of values up to k (60 t)^2 / 2.
      const double scale = k * (60 * t) * (60 * t) / 2;
      EXPECT_NEAR(r.outputs(0, i), expect, 200 * kEps * scale) << "fs " << fs << " k " << i;
    }
  }
}

TEST(Delay, DiscreteDelayIsAShiftRegister) {
  const StateSpace z3 = discrete_delay(3, 1e-3);
  const TimeResponse r = impulse_response(z3, 6);
  EXPECT_EQ(r.outputs, (Eigen::RowVectorXd(6) << 0, 0, 0, 1, 0, 0).finished());
  const ComplexVector g = frequency_response(z3, vec({37.0, 250.0}));
  EXPECT_LT(std::abs(g(0) - std::polar(1.0, -3 * 2 * M_PI * 37.0e-3)), 1e-15);
  EXPECT_LT(std::abs(g(1) - std::polar(1.0, -3 * 2 * M_PI * 250.0e-3)), 1e-15);
  EXPECT_EQ(discrete_delay(0, 1e-3).D()(0, 0), 1.0);
}

// A polynomial whose companion matrix overflows (leading 1e-300, next 1e300): an error naming
// roots, not eigenvalues read from Eigen's workspace.
TEST(Lti, RootsOfAnOverflowingCompanionMatrixIsAnError) {
  try {
    (void)roots(vec({1e-300, 1e300, 1}));
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("roots"), std::string::npos) << e.what();
  }
}

TEST(Analysis, PolesZerosDcGain) {
  const StateSpace g = ss(tf(vec({1, 2}), vec({1, 4, 3})));  // (s+2)/((s+1)(s+3))
  const ComplexVector z = zeros(g);
  ASSERT_EQ(z.size(), 1);
  EXPECT_NEAR(z(0).real(), -2.0, 1e-14);
  const ComplexVector p = poles(g);
  ASSERT_EQ(p.size(), 2);
  EXPECT_NEAR(std::min(p(0).real(), p(1).real()), -3.0, 1e-14);
  EXPECT_NEAR(std::max(p(0).real(), p(1).real()), -1.0, 1e-14);
  EXPECT_NEAR(dcgain(g)(0, 0), 2.0 / 3.0, 1e-15);
  EXPECT_TRUE(is_stable(g));
  // Non-minimum phase with feedthrough: (s - 1)/(s + 1) -> zero at +1.
  const ComplexVector z2 = zeros(ss(tf(vec({1, -1}), vec({1, 1}))));
  ASSERT_EQ(z2.size(), 1);
  EXPECT_NEAR(z2(0).real(), 1.0, 1e-15);
  // Integrator: +inf DC gain, not stable.
  const StateSpace integ = ss(tf(vec({1}), vec({1, 0})));
  EXPECT_EQ(dcgain(integ)(0, 0), std::numeric_limits<double>::infinity());
  EXPECT_FALSE(is_stable(integ));
  // Discrete: 0.5/(z - 0.5) -> 1 at z = 1.
  EXPECT_NEAR(dcgain(ss(tf(vec({0.5}), vec({1, -0.5}), 0.1)))(0, 0), 1.0, 1e-15);
  // roots with trailing zeros: s^2 (s - 2)
  const ComplexVector r = roots(vec({1, -2, 0, 0}));
  ASSERT_EQ(r.size(), 3);
  EXPECT_NEAR(r.cwiseAbs().maxCoeff(), 2.0, 1e-15);
}

TEST(Analysis, MarginsOfAThirdOrderLoopByHand) {
  // L = K / (s (s+1) (s+2)): phase -180 at w = sqrt(2) rad/s where |L| = K/6, so GM = 6/K.
  const double kg = 2.0;
  const StateSpace l = ss(tf(vec({kg}), vec({1, 3, 2, 0})));
  const StabilityMargins m = stability_margins(l, 1e-4, 100.0);
  // Tolerance 1e-10: bisection to 1e-15 relative in f, evaluation error ~1e-15.
  EXPECT_NEAR(m.gain_margin, 6.0 / kg, 1e-10);
  EXPECT_NEAR(m.gm_freq_hz, std::sqrt(2.0) / (2 * M_PI), 1e-10);
  EXPECT_NEAR(m.gain_margin_db, 20 * std::log10(6.0 / kg), 1e-9);
  // Gain crossover: w^2 (w^2 + 1)(w^2 + 4) = K^2, solved here by bisection in w^2.
  double lo = 0;
  double hi = 4;
  for (int i = 0; i < 200; ++i) {
    const double x = 0.5 * (lo + hi);
    (x * (x + 1) * (x + 4) < kg * kg ? lo : hi) = x;
  }
  const double wc = std::sqrt(lo);
  const double pm = 180.0 - 90.0 - (std::atan(wc) + std::atan(wc / 2)) * 180 / M_PI;
  ASSERT_EQ(m.crossings_hz.size(), 1u);
  EXPECT_NEAR(m.crossover_hz, wc / (2 * M_PI), 1e-10);
  EXPECT_NEAR(m.phase_margin_deg, pm, 1e-8);
  EXPECT_NEAR(m.pm_freq_hz, m.crossover_hz, 0.0);
  // Peak sensitivity >= 1/(distance of L to -1) at every frequency, attained at its maximum.
  EXPECT_GT(m.peak_sensitivity, 1.0);
  const ComplexVector lp = frequency_response(l, Vector::Constant(1, m.peak_sensitivity_hz));
  EXPECT_NEAR(m.peak_sensitivity, 1.0 / std::abs(1.0 + lp(0)), 1e-12);
}

TEST(Analysis, MarginsOfADiscreteDelay) {
  // L = 0.5 z^-2: never crosses 0 dB (PM = +inf); phase -180 at f = fs/4 with GM = 2.
  const double t = 1e-3;
  const StateSpace l = series(discrete_delay(2, t), gain(0.5, t));
  const StabilityMargins m = stability_margins(l);
  EXPECT_TRUE(std::isinf(m.phase_margin_deg));
  EXPECT_TRUE(std::isnan(m.crossover_hz));
  EXPECT_NEAR(m.gain_margin, 2.0, 1e-12);
  EXPECT_NEAR(m.gm_freq_hz, 250.0, 1e-9);
  // Peak sensitivity 1/(1 - 0.5) = 2 at fs/4 (where L = -0.5).
  EXPECT_NEAR(m.peak_sensitivity, 2.0, 1e-9);
}

// The evaluator solves a series connection block by block (its strongly connected components);
// these two check that against routes that do not use it.
TEST(FrequencyResponse, ALoopWithALongDelayIsTheProductOfItsFactors) {
  // P: rigid body and two resonances, ZOH at 10 kHz (6 states); C: a lead-lag PID (2 states);
  // z^-63 (63 states, the scenario's maximum sensor delay). The 71-state loop against the
  // product of P and C evaluated alone and e^{-j w 63 T} in closed form.
  const double t = 1e-4;
  Matrix a = Matrix::Zero(6, 6);
  a(0, 1) = 1.0;
  const double wn[2] = {2 * M_PI * 3000.0, 2 * M_PI * 7000.0};
  for (int r = 0; r < 2; ++r) {
    a(2 + 2 * r, 3 + 2 * r) = 1.0;
    a(3 + 2 * r, 2 + 2 * r) = -wn[r] * wn[r];
    a(3 + 2 * r, 3 + 2 * r) = -2 * 0.02 * wn[r];
  }
  Matrix b(6, 1);
  b << 0, 1.3e8, 0, 0.3 * wn[0] * wn[0], 0, 0.1 * wn[1] * wn[1];  // modes' DC gains 0.3, 0.1
  Matrix c(1, 6);
  c << 1, 0, 1, 0, 1, 0;
  const StateSpace p = c2d(ss(a, b, c, Matrix::Zero(1, 1)), t);
  const StateSpace k = ss(tf(vec({2e-4, -3.6e-4, 1.62e-4}), vec({1.0, -1.2, 0.2}), t));
  const int delay = 63;
  const StateSpace loop = series(series(p, discrete_delay(delay, t)), k);
  ASSERT_EQ(loop.nstates(), 6 + delay + 2);
  const Vector f = logspace_hz(1.0, 4999.0, 400);
  const ComplexVector gl = frequency_response(loop, f);
  const ComplexVector gp = frequency_response(p, f);
  const ComplexVector gk = frequency_response(k, f);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const cd z_d = std::polar(1.0, -2 * M_PI * f(i) * t * delay);
    worst = std::max(worst, rel(gl(i), gp(i) * gk(i) * z_d));
  }
  // Tolerance: both routes are LU solves of well-conditioned blocks; the largest term is the
  // plant's near its resonances (peaks 1/(2 zeta) = 25 times their DC gains): 1e-12 relative
  // is 4500 eps, far below any error of ordering or blocking.
  EXPECT_LT(worst, 1e-12);
}

TEST(FrequencyResponse, StatesTheInputDoesNotReachOrThatDoNotReachTheOutputDropOut) {
  // G = 1/(z - 0.5) realised with two extra states: one the input does not reach, with its pole
  // at z = -1, driving the kept state; one the output does not see. G is exactly 1/(z - 0.5), and
  // finite at the Nyquist frequency, where the unreachable state's (z I - A) block is singular
  // (a dense solve of the whole divides by zero there).
  const double t = 1e-3;
  Matrix a(3, 3);
  a << 0.5, 0.3, 0.0,  // x0: the kept state, driven by x1
      0.0, -1.0, 0.0,  // x1: not reached by the input, pole at -1
      0.7, 0.0, 0.2;   // x2: driven by x0, not seen by the output
  Matrix b(3, 1);
  b << 1.0, 0.0, 1.0;
  Matrix c(1, 3);
  c << 1.0, 0.0, 0.0;
  const StateSpace g = ss(a, b, c, Matrix::Zero(1, 1), t);
  const Vector f = vec({0.0, 1.0, 100.0, 499.0, 500.0});
  const ComplexVector h = frequency_response(g, f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const cd z = std::polar(1.0, 2 * M_PI * f(i) * t);
    // Tolerance: one complex division each way: 4 eps.
    EXPECT_LT(rel(h(i), 1.0 / (z - 0.5)), 4 * kEps) << "f = " << f(i);
  }
}

TEST(Analysis, UnwrappedPhaseStartsInMinus360To0AndFollowsTheDelay) {
  // e^{-j w 0.01}: a coarse 5-point grid would alias; the system overload subdivides.
  const StateSpace d = discrete_delay(10, 1e-3);
  const Vector f = vec({1.0, 100.0, 200.0, 400.0, 499.0});
  const Vector ph = unwrapped_phase_deg(d, f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(ph(i), -360.0 * 10 * f(i) * 1e-3, 1e-9) << f(i);
  }
  // First point in (-360, 0]: a response of +1 has phase 0, of j has -270.
  ComplexVector r(2);
  r << cd(1, 0), cd(0, 1);
  EXPECT_EQ(unwrapped_phase_deg(r)(0), 0.0);
  ComplexVector r2(1);
  r2 << cd(0, 1);
  EXPECT_EQ(unwrapped_phase_deg(r2)(0), -270.0);
}

TEST(TimeResponse, ForcedResponseFieldsAndInitialState) {
  // x[k+1] = 0.5 x + u, y = x: from x0 = 2 with u = 0: y = 2, 1, 0.5.
  const StateSpace s(Matrix::Constant(1, 1, 0.5), Matrix::Constant(1, 1, 1.0),
                     Matrix::Constant(1, 1, 1.0), Matrix::Zero(1, 1), 0.1);
  const TimeResponse r = forced_response(s, Matrix::Zero(1, 3), Vector::Constant(1, 2.0));
  EXPECT_EQ(r.time, vec({0.0, 0.1, 0.2}));
  EXPECT_EQ(r.outputs, (Eigen::RowVector3d() << 2, 1, 0.5).finished());
  EXPECT_EQ(r.states, (Eigen::RowVector3d() << 2, 1, 0.5).finished());
  EXPECT_EQ(r.inputs.cols(), 3);
  const TimeResponse st = step_response(s, 3);
  EXPECT_EQ(st.outputs, (Eigen::RowVector3d() << 0, 1, 1.5).finished());
}
