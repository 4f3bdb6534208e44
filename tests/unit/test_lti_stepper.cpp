// DiscreteLtiStepper's documented summation order (lti_stepper.hpp): row products as a pairwise
// tree split at the largest power of two below the length, then the input terms in order; the
// unrolled sizes (1..16) and the run-time fallback give the same bits; the output prediction
// (C A) x + (C B) u follows its documented order and reads C x after the state is set from
// outside; and the stepper agrees with a long-double reference of x <- A x + B u, y = C x (and
// the prediction with C x of the next state) to a stated tolerance.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <utility>
#include <vector>

#include "smlc/kernel/lti_stepper.hpp"

namespace {

TEST(LtiStepperOrder, NineStatesFollowTheDocumentedTree) {
  // Values whose sum depends on the order in double: 1e16 + 1 - 1e16 style cancellations.
  std::array<double, 16> row{}, x{};
  const double v[9] = {1e16, 1.0, -1e16, 1.0, 3.0, 1e-3, -3.0, 7e15, -7e15};
  for (int j = 0; j < 9; ++j) {
    row[j] = 1.0;
    x[j] = v[j];
  }
  const double expected =
      (((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]))) + v[8];
  const double got = smlc::detail::lti_tree_sum<0, 9>([&](int j) { return row[j] * x[j]; });
  EXPECT_EQ(std::memcmp(&got, &expected, sizeof got), 0) << got << " vs " << expected;
  // The sequential order gives a different value here, so the test can tell the two apart.
  double seq = 0;
  for (double e : v) seq = seq + e;
  EXPECT_NE(seq, expected);
}

TEST(LtiStepperOrder, UnrolledAndRunTimeTreesGiveTheSameBits) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  // 17 entries: the checks below run n = 1..17 (17 is past the unrolled sizes: the fallback).
  std::array<double, 17> row{}, x{};
  for (int j = 0; j < 17; ++j) {
    row[j] = dist(rng) * std::pow(10.0, 8 * dist(rng));
    x[j] = dist(rng) * std::pow(10.0, 8 * dist(rng));
  }
  auto check = [&]<int N>() {
    const auto term = [&](int j) { return row[j] * x[j]; };
    const double a = smlc::detail::lti_tree_sum<0, N>(term);
    const double b = smlc::detail::lti_tree_sum(term, 0, N);
    EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "n = " << N;
  };
  [&]<int... N>(std::integer_sequence<int, N...>) { (check.template operator()<N>(), ...); }
  (std::integer_sequence<int, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17>{});
}

// A random stable system of n states, m = 2 inputs, p = 2 outputs.
struct System {
  Eigen::MatrixXd a, b, c, d;
};
System random_system(int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  System s{Eigen::MatrixXd(n, n), Eigen::MatrixXd(n, 2), Eigen::MatrixXd(2, n),
           Eigen::MatrixXd(2, 2)};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) s.a(i, j) = dist(rng) * 0.9 / n;  // row sums < 0.9: stable
    s.b(i, 0) = dist(rng);
    s.b(i, 1) = dist(rng);
    s.c(0, i) = dist(rng);
    s.c(1, i) = dist(rng);
  }
  s.d << dist(rng), dist(rng), dist(rng), dist(rng);
  return s;
}

// The unrolled column-by-column update gives, per state, the bits of the documented row order:
// tree(A x) of the row, then + B u in input order; y = tree(C x) + D u.
TEST(LtiStepperOrder, StepMatchesTheRowOrderBitForBit) {
  for (int n : {1, 2, 3, 5, 9, 16, 17, 20}) {
    const System s = random_system(n, 7u * static_cast<unsigned>(n));
    smlc::DiscreteLtiStepper<double, 24, 2, 2> lti;
    ASSERT_TRUE(lti.init(s.a, s.b, s.c, s.d));
    std::array<double, 24> x{};
    for (int k = 0; k < 50; ++k) {
      const double u[2] = {std::sin(0.2 * k), std::cos(0.3 * k)};
      for (int i = 0; i < 2; ++i) {
        double y = smlc::detail::lti_tree_sum([&](int j) { return s.c(i, j) * x[j]; }, 0, n);
        y = y + s.d(i, 0) * u[0];
        y = y + s.d(i, 1) * u[1];
        const double got = lti.output(i, u);
        ASSERT_EQ(std::memcmp(&got, &y, sizeof y), 0) << "n = " << n << " k = " << k;
      }
      std::array<double, 24> nx{};
      for (int i = 0; i < n; ++i) {
        nx[i] = smlc::detail::lti_tree_sum([&](int j) { return s.a(i, j) * x[j]; }, 0, n);
        nx[i] = nx[i] + s.b(i, 0) * u[0];
        nx[i] = nx[i] + s.b(i, 1) * u[1];
      }
      x = nx;
      lti.step(u);
      ASSERT_EQ(std::memcmp(x.data(), lti.state().data(), sizeof(double) * n), 0)
          << "n = " << n << " k = " << k;
    }
  }
}

// Every size 1..20 (the unrolled ones and, with MaxStates = 24, the run-time path) agrees with
// a long-double reference over 200 steps.
TEST(LtiStepperOrder, AgreesWithALongDoubleReference) {
  for (int n = 1; n <= 20; ++n) {
    const System s = random_system(n, 100u + static_cast<unsigned>(n));
    smlc::DiscreteLtiStepper<double, 24, 2, 2> lti;
    ASSERT_TRUE(lti.init(s.a, s.b, s.c, s.d)) << "n = " << n;
    std::vector<long double> x(static_cast<std::size_t>(n), 0.0L);
    for (int k = 0; k < 200; ++k) {
      const double u[2] = {std::sin(0.1 * k), std::cos(0.37 * k)};
      for (int i = 0; i < 2; ++i) {
        long double y = 0;
        for (int j = 0; j < n; ++j) y += static_cast<long double>(s.c(i, j)) * x[j];
        y +=
            static_cast<long double>(s.d(i, 0)) * u[0] + static_cast<long double>(s.d(i, 1)) * u[1];
        // |x| and |y| stay O(10) here; rounding of a few hundred operations of O(10) values in
        // double is below 1e-12 (50 ulp of 10 is ~1e-13), so 1e-12 absolute separates an
        // order-of-summation difference from a wrong coefficient or a missed term (O(1e-2)).
        EXPECT_NEAR(lti.output(i, u), static_cast<double>(y), 1e-12) << "n = " << n << " k = " << k;
      }
      std::vector<long double> nx(static_cast<std::size_t>(n), 0.0L);
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) nx[i] += static_cast<long double>(s.a(i, j)) * x[j];
        nx[i] +=
            static_cast<long double>(s.b(i, 0)) * u[0] + static_cast<long double>(s.b(i, 1)) * u[1];
      }
      x = nx;
      lti.step(u);
    }
  }
}

// The prediction row: (C A)_j and (C B)_j formed at init as tree sums over i of C(0, i) A(i, j)
// (B(i, j)); the prediction made by step() is the tree over j of (C A)_j x_j, then + (C B)_j u_j
// in input order, bit for bit, for the unrolled sizes and the run-time path.
TEST(LtiStepperPrediction, FollowsTheDocumentedOrderBitForBit) {
  for (int n : {1, 2, 3, 5, 9, 16, 17, 20}) {
    const System s = random_system(n, 11u * static_cast<unsigned>(n));
    smlc::DiscreteLtiStepper<double, 24, 2, 2> lti;
    ASSERT_TRUE(lti.init(s.a, s.b, s.c, s.d));
    std::array<double, 24> ca{};
    std::array<double, 2> cb{};
    for (int j = 0; j < n; ++j) {
      ca[j] = smlc::detail::lti_tree_sum([&](int i) { return s.c(0, i) * s.a(i, j); }, 0, n);
    }
    for (int j = 0; j < 2; ++j) {
      cb[j] = smlc::detail::lti_tree_sum([&](int i) { return s.c(0, i) * s.b(i, j); }, 0, n);
    }
    for (int k = 0; k < 50; ++k) {
      const double u[2] = {std::sin(0.2 * k), std::cos(0.3 * k)};
      const std::array<double, 24> x = lti.state();
      double want = smlc::detail::lti_tree_sum([&](int j) { return ca[j] * x[j]; }, 0, n);
      want = want + cb[0] * u[0];
      want = want + cb[1] * u[1];
      lti.step(u);
      const double got = lti.predicted_output();
      ASSERT_EQ(std::memcmp(&got, &want, sizeof want), 0) << "n = " << n << " k = " << k;
    }
  }
}

// Before the first step, after reset() and after a write access to state(), the harness reads
// C x of the state as set (there is no prediction for a state the stepper did not make).
TEST(LtiStepperPrediction, ReadsCxOfAStateSetFromOutside) {
  const System s = random_system(9, 5u);
  smlc::DiscreteLtiStepper<double, 16, 2, 2> lti;
  ASSERT_TRUE(lti.init(s.a, s.b, s.c, s.d));
  const double zero = lti.predicted_output();
  EXPECT_EQ(zero, 0.0);
  for (int i = 0; i < 9; ++i) lti.state()[i] = 0.1 * (i + 1);
  double cx = lti.output_state_only(0);
  double got = lti.predicted_output();
  EXPECT_EQ(std::memcmp(&got, &cx, sizeof cx), 0);
  const double u[2] = {0.5, -0.25};
  lti.step(u);
  lti.step(u);
  lti.state()[3] = 2.0;  // a restored state: the prediction of the old state is void
  cx = lti.output_state_only(0);
  got = lti.predicted_output();
  EXPECT_EQ(std::memcmp(&got, &cx, sizeof cx), 0);
  lti.step(u);
  lti.reset();
  EXPECT_EQ(lti.predicted_output(), 0.0);
}

// The prediction is C x of the new state up to rounding: over 500 steps of random systems of
// 1..20 states, |prediction - C x| stays below 1e-12 (|x|, |y| are O(10) here: a few hundred
// roundings of O(10) values in double are ~1e-13; a wrong row or a missing input term is O(0.1)).
TEST(LtiStepperPrediction, AgreesWithCxOfTheNextState) {
  for (int n = 1; n <= 20; ++n) {
    const System s = random_system(n, 300u + static_cast<unsigned>(n));
    smlc::DiscreteLtiStepper<double, 24, 2, 2> lti;
    ASSERT_TRUE(lti.init(s.a, s.b, s.c, s.d));
    for (int k = 0; k < 500; ++k) {
      const double u[2] = {std::sin(0.1 * k), std::cos(0.37 * k)};
      lti.step(u);
      EXPECT_NEAR(lti.predicted_output(), lti.output_state_only(0), 1e-12)
          << "n = " << n << " k = " << k;
    }
  }
}

}  // namespace
