// The two-link arm of the n = 2 demonstration: Condition 2 (M' - 2C skew-symmetric, Eq. 3),
// the Christoffel C against the textbook closed form, energy conservation, RK4's order.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <stdexcept>

#include "smlc/plant/two_link_arm.hpp"

namespace {

using smlc::TwoLinkArm;
using Vec2 = TwoLinkArm::Vec2;
using Mat2 = TwoLinkArm::Mat2;

double energy(const TwoLinkArm& arm, const TwoLinkArm::State& x) {
  const auto& p = arm.parameters();
  const Vec2 q = x.head<2>(), qd = x.tail<2>();
  const double kinetic = 0.5 * qd.dot(arm.inertia(q) * qd);
  const double potential = (p.m1_kg * p.lc1_m + p.m2_kg * p.l1_m) * p.g_m_s2 * std::sin(q(0)) +
                           p.m2_kg * p.lc2_m * p.g_m_s2 * std::sin(q(0) + q(1));
  return kinetic + potential;
}

TEST(TwoLinkArm, MdotMinusTwoCIsSkewSymmetric) {
  const TwoLinkArm arm;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0), rate(-5.0, 5.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec2 q(angle(rng), angle(rng)), qd(rate(rng), rate(rng));
    // M' along the motion, by a central difference independent of inertia_partial():
    // truncation eps^2 |M'''| |qd|^3 / 6 ~ 1e-10 and rounding 1e-16 / eps ~ 1e-11 (eps = 1e-5).
    const double eps = 1e-5;
    const Mat2 mdot = (arm.inertia(q + eps * qd) - arm.inertia(q - eps * qd)) / (2 * eps);
    const Mat2 n = mdot - 2.0 * arm.coriolis(q, qd);
    EXPECT_LT((n + n.transpose()).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
    const Vec2 x(rate(rng), rate(rng));
    EXPECT_NEAR(x.dot(n * x), 0.0, 1e-8 * x.squaredNorm());  // Eq. (3)
    // And it is not trivially zero: C carries the Coriolis and centripetal terms.
    EXPECT_GT(arm.coriolis(q, qd).cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(TwoLinkArm, ChristoffelCMatchesTheTextbookClosedForm) {
  const TwoLinkArm arm;
  const auto& p = arm.parameters();
  const double b = p.m2_kg * p.l1_m * p.lc2_m;
  for (const Vec2& q : {Vec2(0.3, -1.1), Vec2(2.0, 0.7), Vec2(-1.0, 3.0)}) {
    for (const Vec2& qd : {Vec2(1.5, -0.4), Vec2(-2.0, 3.0)}) {
      const double s2 = std::sin(q(1));
      Mat2 expected;
      expected << -b * s2 * qd(1), -b * s2 * (qd(0) + qd(1)), b * s2 * qd(0), 0.0;
      // The same few products in another order: a few ulps of b |qd|.
      EXPECT_LT((arm.coriolis(q, qd) - expected).cwiseAbs().maxCoeff(), 1e-15);
    }
  }
}

TEST(TwoLinkArm, InertiaIsSymmetricPositiveDefinite) {
  const TwoLinkArm arm;
  for (double q2 = -3.2; q2 < 3.2; q2 += 0.1) {
    const Mat2 m = arm.inertia(Vec2(0.0, q2));
    EXPECT_EQ(m(0, 1), m(1, 0));
    EXPECT_GT(m(0, 0), 0);
    EXPECT_GT(m.determinant(), 0);
  }
}

TEST(TwoLinkArm, InverseDynamicsIsTheInverseOfTheForwardDynamics) {
  const TwoLinkArm arm;
  const Vec2 q(0.4, -0.9), qd(1.2, -2.5), qdd(3.0, -7.0);
  const Vec2 u = arm.torque(q, qd, qdd);
  // Solving the 2x2 system by Cramer's rule: condition number of M times eps.
  EXPECT_LT((arm.acceleration(q, qd, u) - qdd).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TwoLinkArm, Rk4ConservesEnergyToFourthOrder) {
  const TwoLinkArm arm;
  TwoLinkArm::State x0;
  x0 << 0.3, 0.5, 0.0, 0.0;  // released at rest: it swings under gravity
  auto drift = [&](double dt) {
    TwoLinkArm::State x = x0;
    const double e0 = energy(arm, x);
    for (double t = 0; t < 1.0 - 1e-12; t += dt) arm.step(x, Vec2::Zero(), dt);
    return std::abs(energy(arm, x) - e0);
  };
  const double coarse = drift(1e-2), fine = drift(5e-3);
  EXPECT_LT(fine, 1e-5);  // the swing's energy is ~1 J; RK4 at 5 ms keeps it to 1e-5
  // Halving dt divides the error by ~2^4 (RK4); allow 2^3 for the pre-asymptotic range.
  EXPECT_GT(coarse / fine, 8.0) << coarse << " " << fine;
}

TEST(TwoLinkArm, SubstepsEqualSmallerSteps) {
  const TwoLinkArm arm;
  TwoLinkArm::State a, b;
  a << 0.1, 0.2, 0.3, -0.4;
  b = a;
  const Vec2 u(1.0, -0.5);
  arm.step(a, u, 1e-3, 4);
  for (int i = 0; i < 4; ++i) arm.step(b, u, 0.25e-3);
  EXPECT_EQ(a, b);  // same arithmetic, same order
}

TEST(TwoLinkArm, BadStepArgumentsThrowNamingThem) {
  const TwoLinkArm arm;
  TwoLinkArm::State x = TwoLinkArm::State::Zero();
  try {
    arm.step(x, Vec2::Zero(), -1e-3);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "TwoLinkArm::step: dt_s = -0.001: must be a finite number > 0 s");
  }
  try {
    arm.step(x, Vec2::Zero(), 1e-3, 0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "TwoLinkArm::step: substeps = 0: must be >= 1");
  }
}

}  // namespace
