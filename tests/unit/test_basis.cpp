// The learning basis of Eqs. (11)-(14) and Figs. 2-4: the kernel's z_i(t) against an independent
// numerical quadrature, the sums of z and of the shape functions, table mode against closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "smlc/kernel/basis.hpp"
#include "smlc/kernel/smlc.hpp"

namespace {

using smlc::KernelNormalization;
using smlc::SlidingModeLearningController;
using smlc::SmlcConfig;

// ---- An independent z_i(t), written from the paper's definitions in seconds (not units of h):
// Ker(t, tau) is the periodic triangle of base sp centred at t (Fig. 4), Phi_i(tau) the periodic
// hat of support 2h centred at i h (Fig. 2), and z_i(t) = int_0^T Ker(t, tau) Phi_i(tau) dtau
// (Eqs. 12-13, our reading). Integrated with 5-point Gauss-Legendre between every breakpoint of
// either function: the integrand is a polynomial of degree <= 2 on each piece, and the rule is
// exact to degree 9, so the quadrature is exact up to rounding.

double periodic_offset(double x, double period) {  // x mapped to [-T/2, T/2)
  double r = std::fmod(x, period);
  if (r < -0.5 * period) r += period;
  if (r >= 0.5 * period) r -= period;
  return r;
}

double kernel_s(double t, double tau, double sp, double period, bool peak_one) {
  const double half = 0.5 * sp;
  const double d = std::abs(periodic_offset(tau - t, period));
  if (d >= half) return 0.0;
  return peak_one ? (half - d) / half : (half - d) / (half * half);
}

double shape_s(int i, double tau, double h, double period) {
  const double d = std::abs(periodic_offset(tau - i * h, period));
  return d < h ? 1.0 - d / h : 0.0;
}

double z_quadrature(int i, double t, double sp, double period, int n, bool peak_one) {
  const double h = period / n;
  std::vector<double> pts = {0.0, period};
  auto add = [&](double x) {
    double r = std::fmod(x, period);
    if (r < 0) r += period;
    pts.push_back(r);
  };
  for (double x : {t - 0.5 * sp, t, t + 0.5 * sp}) add(x);
  for (int k = -1; k <= 1; ++k) add((i + k) * h);
  std::sort(pts.begin(), pts.end());
  static const double xg[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                               0.9061798459386640};
  static const double wg[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                               0.4786286704993665, 0.2369268850561891};
  double sum = 0.0;
  for (std::size_t p = 0; p + 1 < pts.size(); ++p) {
    const double a = pts[p], b = pts[p + 1];
    if (!(b > a)) continue;
    const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
    for (int g = 0; g < 5; ++g) {
      const double tau = mid + half * xg[g];
      sum += half * wg[g] * kernel_s(t, tau, sp, period, peak_one) * shape_s(i, tau, h, period);
    }
  }
  return sum;
}

// z_i(t) for all i from the controller's own regressor (images of one index summed).
std::vector<double> z_kernel(const SlidingModeLearningController<double>& c, double fraction) {
  std::vector<int> idx(static_cast<std::size_t>(c.active_count()));
  std::vector<double> z(idx.size());
  const int count = c.regressor(fraction, idx, z);
  std::vector<double> out(static_cast<std::size_t>(c.config().N), 0.0);
  for (int a = 0; a < count; ++a) out[static_cast<std::size_t>(idx[a])] += z[a];
  return out;
}

SmlcConfig basis_config(int n, double period_s, double sp_over_h, KernelNormalization norm) {
  SmlcConfig c;
  c.K = 1.0;
  c.N = n;
  c.period_s = period_s;
  c.sp_s = sp_over_h * period_s / n;
  c.kernel_normalization = norm;
  c.allow_undersampled_basis = true;  // only the basis is used here
  return c;
}

// Positions covering Fig. 4's three cases: the kernel wrapping at the start (0 < t < sp/2),
// inside, and wrapping at the end (T - sp/2 < t < T), plus knots and odd fractions.
std::vector<double> probe_fractions() {
  std::vector<double> f = {0.0, 1e-9,          0.013, 0.05, 0.1,  0.25,  0.3333333333333333,
                           0.5, 0.61803398875, 0.75,  0.9,  0.95, 0.987, 1.0 - 1e-9};
  for (int k = 0; k < 37; ++k) f.push_back(k / 37.0);
  return f;
}

struct BasisCase {
  int n;
  double sp_over_h;
};

class ZAgainstQuadrature : public ::testing::TestWithParam<BasisCase> {};

TEST_P(ZAgainstQuadrature, ClosedFormMatchesGaussLegendre) {
  const BasisCase bc = GetParam();
  const double period_s = 0.7;  // arbitrary, not a power of two: exercises the unit scaling
  for (auto norm : {KernelNormalization::kUnitArea, KernelNormalization::kPeakOne}) {
    SlidingModeLearningController<double> c;
    ASSERT_EQ(c.init(basis_config(bc.n, period_s, bc.sp_over_h, norm), 1e-3),
              smlc::InitStatus::kOk);
    const double sp = c.config().sp_s;
    const bool peak = norm == KernelNormalization::kPeakOne;
    // z is at most 1 (unit area) or sp/2 s (peak one); both quadrature and closed form are
    // exact up to rounding, so 1e-12 of that scale leaves a few hundred ulps of headroom.
    const double scale = peak ? 0.5 * sp : 1.0;
    for (double f : probe_fractions()) {
      const std::vector<double> zk = z_kernel(c, f);
      for (int i = 0; i < bc.n; ++i) {
        const double zq = z_quadrature(i, f * period_s, sp, period_s, bc.n, peak);
        EXPECT_NEAR(zk[static_cast<std::size_t>(i)], zq, 1e-12 * scale)
            << "N=" << bc.n << " sp/h=" << bc.sp_over_h << " peak_one=" << peak << " f=" << f
            << " i=" << i;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Spans, ZAgainstQuadrature,
    ::testing::Values(BasisCase{5, 0.3}, BasisCase{5, 1.0}, BasisCase{5, 1.5}, BasisCase{5, 2.0},
                      BasisCase{10, 3.0}, BasisCase{10, 7.3}, BasisCase{100, 1.5},
                      BasisCase{3, 2.9},  // window wider than the period: images overlap
                      BasisCase{2, 2.0},  // sp = T with N = 2: every index appears twice
                      BasisCase{5, 5.0},  // sp = T
                      BasisCase{4, 3.999}));

TEST(Basis, DiracKernelGivesTheShapeFunctions) {
  // sp = 0: z_i(t) = Phi_i(t) (DESIGN.md section 2).
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(basis_config(8, 1.0, 0.0, KernelNormalization::kUnitArea), 1e-3),
            smlc::InitStatus::kOk);
  for (double f : probe_fractions()) {
    const std::vector<double> zk = z_kernel(c, f);
    for (int i = 0; i < 8; ++i) {
      // One subtraction and one division per value: a few ulps.
      EXPECT_NEAR(zk[static_cast<std::size_t>(i)], shape_s(i, f, 1.0 / 8, 1.0), 1e-15)
          << "f=" << f << " i=" << i;
    }
  }
}

TEST(Basis, ShapeFunctionsArePartitionOfUnity) {
  // Sum_i Phi_i(t) = 1 for every t (Fig. 2, periodic axis).
  for (int n : {2, 3, 7, 100}) {
    for (double f : probe_fractions()) {
      const double x = f * n;
      double sum = 0.0;
      for (long j = static_cast<long>(std::floor(x)) - 2; j <= static_cast<long>(x) + 2; ++j) {
        sum += smlc::basis::hat(x - static_cast<double>(j));
      }
      EXPECT_NEAR(sum, 1.0, 4e-16 * n) << "N=" << n << " f=" << f;  // rounding of x = f N
    }
  }
}

TEST(Basis, SumOfZIsConstantInTime) {
  // Sum_i z_i(t) = integral of Ker = 1 (unit area) or sp/2 (peak one), for every t.
  for (const BasisCase bc : {BasisCase{2, 2.0}, BasisCase{5, 1.5}, BasisCase{10, 3.0},
                             BasisCase{100, 0.0}, BasisCase{100, 7.3}, BasisCase{3, 2.9}}) {
    for (auto norm : {KernelNormalization::kUnitArea, KernelNormalization::kPeakOne}) {
      if (bc.sp_over_h == 0 && norm == KernelNormalization::kPeakOne) continue;  // refused
      SlidingModeLearningController<double> c;
      ASSERT_EQ(c.init(basis_config(bc.n, 2.0, bc.sp_over_h, norm), 1e-3), smlc::InitStatus::kOk);
      const double expected = norm == KernelNormalization::kPeakOne ? 0.5 * c.config().sp_s : 1.0;
      for (double f : probe_fractions()) {
        const std::vector<double> zk = z_kernel(c, f);
        double sum = 0.0;
        for (double z : zk) sum += z;
        // A sum of a handful of O(1) terms, each exact to a few ulps.
        EXPECT_NEAR(sum, expected, 1e-14 * expected)
            << "N=" << bc.n << " sp/h=" << bc.sp_over_h << " f=" << f;
      }
    }
  }
}

TEST(Basis, ZIsZeroOutsideTheWindowAndNonNegative) {
  SlidingModeLearningController<double> c;
  ASSERT_EQ(c.init(basis_config(50, 1.0, 3.0, KernelNormalization::kUnitArea), 1e-3),
            smlc::InitStatus::kOk);
  EXPECT_EQ(c.active_count(), 5);  // ceil(2 (sp/(2h) + 1)): the integers in (x - 2.5, x + 2.5)
  for (double f : probe_fractions()) {
    const std::vector<double> zk = z_kernel(c, f);
    int nonzero = 0;
    for (double z : zk) {
      EXPECT_GE(z, 0.0);
      nonzero += z > 0;
    }
    EXPECT_LE(nonzero, 5) << "f=" << f;  // sp/h + 2 shape functions overlap the window
  }
}

// Table mode (rational clock) and closed form give the same bits, in the learned state and the
// outputs, with and without the phase lead.
TEST(Basis, TableAndClosedFormGiveTheSameBits) {
  for (int lead : {0, 7}) {
    for (double sp_over_h : {0.0, 1.5, 3.0}) {
      SmlcConfig cfg = basis_config(25, 1.0 / 60.0, sp_over_h, KernelNormalization::kUnitArea);
      cfg.allow_undersampled_basis = false;
      cfg.K = 2e-5;
      cfg.Lambda = 2000.0;
      cfg.KL = 0.05;
      cfg.lead_samples = lead;
      SlidingModeLearningController<double> table, closed;
      ASSERT_EQ(table.init(cfg, 1e-5), smlc::InitStatus::kOk);
      cfg.max_table_entries = 0;
      ASSERT_EQ(closed.init(cfg, 1e-5), smlc::InitStatus::kOk);
      ASSERT_TRUE(table.uses_table());
      ASSERT_FALSE(closed.uses_table());
      for (int k = 0; k < 6000; ++k) {  // 3.6 periods: the phases repeat after 3 (5000 samples)
        const double e = std::sin(0.001 * k) + 0.3 * std::cos(0.0173 * k);
        const auto a = table.step(e);
        const auto b = closed.step(e);
        ASSERT_EQ(std::memcmp(&a.u, &b.u, sizeof a.u), 0) << "k=" << k;
        ASSERT_EQ(std::memcmp(&a.w, &b.w, sizeof a.w), 0) << "k=" << k;
      }
      ASSERT_EQ(std::memcmp(table.coefficients().data(), closed.coefficients().data(),
                            table.coefficients().size_bytes()),
                0);
    }
  }
}

}  // namespace
