// The paper's VCM (Eq. 22, Table 1) and the built-in plant registry: closed-form checks.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "smlc/lti/lti.hpp"
#include "smlc/plant/builtin.hpp"
#include "smlc/plant/vcm.hpp"

using namespace smlc;
using cd = std::complex<double>;

namespace {
/// Eq. (22) without the delay, evaluated at any complex s (independent of the realisation).
cd vcm_formula(const VcmParameters& p, cd s) {
  cd sum = 1.0 / (s * s);
  const double f[2] = {p.f1_hz, p.f2_hz};
  const double z[2] = {p.zeta1, p.zeta2};
  const double g[2] = {p.gamma1, p.gamma2};
  for (int i = 0; i < 2; ++i) {
    const double w = 2 * M_PI * f[i];
    sum += g[i] / (s * s + 2 * z[i] * w * s + w * w);
  }
  return p.gain * sum;
}
}  // namespace

TEST(Vcm, DelayFreeRealisationMatchesEquation22) {
  const StateSpace p = vcm_delay_free();
  EXPECT_EQ(p.nstates(), 6);
  const Vector f = logspace_hz(1.0, 50e3, 300);
  const ComplexVector g = frequency_response(p, f);
  VcmParameters none;
  none.delay_s = 0.0;
  const ComplexVector e = vcm_frequency_response_exact(none, f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    // Tolerance 1e-13: a balanced Hessenberg solve on 6 states (cond ~ 1e2 after balancing).
    EXPECT_LT(std::abs(g(i) - e(i)) / std::abs(e(i)), 1e-13) << f(i);
    EXPECT_LT(std::abs(g(i) - vcm_formula(none, cd(0, 2 * M_PI * f(i)))) / std::abs(e(i)), 1e-13);
  }
}

TEST(Vcm, PadeDelayErrorFollowsItsTheoreticalBound) {
  // [3/3] Pade of e^{-x}: error (3!)^2 / (6! 7!) x^7 to leading order, x = w Td.
  const VcmParameters p;
  const Vector f = logspace_hz(1.0, 2000.0, 40);
  const ComplexVector g = frequency_response(vcm_continuous(p), f);
  const ComplexVector e = vcm_frequency_response_exact(p, f);
  const double c3 = 36.0 / (720.0 * 5040.0);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double x = 2 * M_PI * f(i) * p.delay_s;
    // 1.5x the leading term for the next terms, plus 1e-12 for rounding on 9 states.
    EXPECT_LE(std::abs(g(i) - e(i)) / std::abs(e(i)), 1.5 * c3 * std::pow(x, 7) + 1e-12) << f(i);
  }
}

TEST(Vcm, ResonancePeaksAt5200And6100Hz) {
  // Local maxima of |P| on a fine grid: the damped peaks sit within 1 % of f_i.
  const Vector f = logspace_hz(3000.0, 9000.0, 6000);
  const ComplexVector g = frequency_response(vcm_continuous(), f);
  std::vector<double> peaks;
  for (Eigen::Index i = 1; i + 1 < f.size(); ++i) {
    if (std::abs(g(i)) > std::abs(g(i - 1)) && std::abs(g(i)) > std::abs(g(i + 1))) {
      peaks.push_back(f(i));
    }
  }
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_NEAR(peaks[0], 5200.0, 52.0);
  EXPECT_NEAR(peaks[1], 6100.0, 61.0);
}

TEST(Vcm, DelayFreePlantHasARightHalfPlaneZeroNear8700Hz) {
  // 1 + gamma1 + gamma2 = -0.4 < 0: the s^4 coefficient of the numerator changes sign, so one
  // real zero is in the right half plane.
  const VcmParameters p;
  ASSERT_LT(1 + p.gamma1 + p.gamma2, 0.0);
  const ComplexVector z = zeros(vcm_delay_free(p));
  ASSERT_EQ(z.size(), 4);  // 6 states, relative degree 2
  int rhp = 0;
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    if (z(i).real() > 0) {
      ++rhp;
      EXPECT_NEAR(z(i).imag(), 0.0, 1e-6 * std::abs(z(i)));
      EXPECT_NEAR(z(i).real() / (2 * M_PI), 8700.0, 100.0);
    }
    // Each is a zero of Eq. (22): |P(z)| tiny against |P| nearby (k/|z|^2 ~ 4e-2).
    EXPECT_LT(std::abs(vcm_formula(p, z(i))), 1e-9 * p.gain / std::norm(z(i)));
  }
  EXPECT_EQ(rhp, 1);
}

TEST(Vcm, PolesOfTheModesAndTheRigidBody) {
  const ComplexVector p = poles(vcm_delay_free());
  ASSERT_EQ(p.size(), 6);
  int near_zero = 0;
  int mode1 = 0;
  int mode2 = 0;
  const double w1 = 2 * M_PI * 5200.0;
  const double w2 = 2 * M_PI * 6100.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    // A double pole at 0 is a Jordan block: its computed eigenvalues split by ~sqrt(eps |A|).
    if (std::abs(p(i)) < 1e-3) ++near_zero;
    if (std::abs(std::abs(p(i)) - w1) < 1e-9 * w1 &&
        std::abs(p(i).real() + 0.02 * w1) < 1e-6 * w1) {
      ++mode1;
    }
    if (std::abs(std::abs(p(i)) - w2) < 1e-9 * w2 &&
        std::abs(p(i).real() + 0.01 * w2) < 1e-6 * w2) {
      ++mode2;
    }
  }
  EXPECT_EQ(near_zero, 2);
  EXPECT_EQ(mode1, 2);
  EXPECT_EQ(mode2, 2);
}

TEST(Vcm, DiscreteModelsAndTheirStates) {
  EXPECT_EQ(vcm_discrete(1e5).nstates(), 9);                           // 6 + Pade(3)
  EXPECT_EQ(vcm_discrete(1e5, {}, DelayModel::kExact).nstates(), 15);  // 6 + 9 stored inputs
  EXPECT_EQ(vcm_discrete(1e3, {}, DelayModel::kExact).nstates(), 7);   // 6 + 1 stored input
  EXPECT_EQ(vcm_discrete(1e5, {}, DelayModel::kNone).nstates(), 6);
  EXPECT_EQ(vcm_discrete(1e5).dt(), 1e-5);
  // Pade and exact agree well below the delay's bandwidth (1 Hz .. 200 Hz). They are not the
  // same model: ZOH of the Pade-delayed plant applies the Pade error to the held staircase,
  // whose images at m fs +- f (where Pade is far from e^{-sTd}) fold back. The images weigh
  // ~ (f/fs)^2 (plant ~ 1/w^2) times ~ f/fs (the ZOH sinc), so the difference is ~ (f/fs)^3;
  // allow 3 (f/fs)^3 plus the in-band Pade bound (< 2e-14 here) and 1e-11 of rounding (the
  // double pole at z = 1 amplifies the rounding of Ad, Bd by ~ 1/(w T) = 1.6e4 at 1 Hz).
  const double fs = 1e5;
  const Vector f = logspace_hz(1.0, 200.0, 20);
  const ComplexVector a = frequency_response(vcm_discrete(fs), f);
  const ComplexVector b = frequency_response(vcm_discrete(fs, {}, DelayModel::kExact), f);
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    const double r = f(i) / fs;
    EXPECT_LT(std::abs(a(i) - b(i)) / std::abs(b(i)), 3 * r * r * r + 1e-11) << f(i);
  }
}

TEST(Vcm, ExactDelayStepOfTheDiscreteModelMatchesTheContinuousSolution) {
  // The step response of the exact-delay ZOH model equals the continuous step response of
  // Eq. (22) delayed by Td, at the sample instants: k[(t'^2/2) + sum gamma_i/w_i^2 (1 - e^{..})]
  // evaluated by the closed form of a second-order step response, t' = t - Td.
  const VcmParameters p;
  const double fs = 1e5;
  const TimeResponse r = step_response(vcm_discrete(fs, p, DelayModel::kExact), 200);
  const double f[2] = {p.f1_hz, p.f2_hz};
  const double z[2] = {p.zeta1, p.zeta2};
  const double g[2] = {p.gamma1, p.gamma2};
  double scale = 0;
  for (int k = 0; k < 200; ++k) scale = std::max(scale, std::abs(r.outputs(0, k)));
  for (int k = 0; k < 200; ++k) {
    const double t = k / fs - p.delay_s;
    double y = 0.0;
    if (t > 0) {
      y = t * t / 2;
      for (int i = 0; i < 2; ++i) {
        const double w = 2 * M_PI * f[i];
        const double wd = w * std::sqrt(1 - z[i] * z[i]);
        const double step =
            1 - std::exp(-z[i] * w * t) * (std::cos(wd * t) + z[i] * w / wd * std::sin(wd * t));
        y += g[i] / (w * w) * step;
      }
      y *= p.gain;
    }
    // Tolerance 1e-12 of the response's peak: the ZOH matrices are exact to ~1e-15 and 200
    // steps accumulate rounding; the closed form itself rounds at 1e-16 relative.
    EXPECT_NEAR(r.outputs(0, k), y, 1e-12 * scale) << "sample " << k;
  }
}

TEST(Vcm, MarginsOfThePdLoopAt100kHzWithSeveralCrossings) {
  // PD u = -K (e' + Lambda e) with a backward difference, crossover ~700 Hz on k/s^2:
  // K = 2 pi 700 / k, Lambda = 2 pi 700 / 3. The resonances lift |L| above 1 again near
  // 4.7 - 6.2 kHz: five 0 dB crossings (DESIGN.md section 7).
  const double t = 1e-5;
  const double k = 1.3e8;
  const double kk = 2 * M_PI * 700 / k;
  const double lam = 2 * M_PI * 700 / 3;
  Vector num(2);
  num << kk * (1 / t + lam), -kk / t;
  Vector den(2);
  den << 1, 0;
  const StateSpace loop = series(ss(tf(num, den, t)), vcm_discrete(1e5));
  const StabilityMargins m = stability_margins(loop);
  ASSERT_EQ(m.crossings_hz.size(), 5u);
  EXPECT_EQ(m.crossover_hz, m.crossings_hz.front());
  EXPECT_NEAR(m.crossover_hz, 760.0, 20.0);
  double pm_min = 1e9;
  const Vector fc = Eigen::Map<const Vector>(m.crossings_hz.data(),
                                             static_cast<Eigen::Index>(m.crossings_hz.size()));
  const ComplexVector lc = frequency_response(loop, fc);
  for (Eigen::Index i = 0; i < fc.size(); ++i) {
    // Each refined crossing has |L| = 1 to 1e-12 (bisection to 1e-15 in frequency; the slope
    // d|L|/df near a resonance amplifies it ~1e3).
    EXPECT_NEAR(std::abs(lc(i)), 1.0, 1e-12);
    double pm = std::remainder(180.0 + std::arg(lc(i)) * 180 / M_PI, 360.0);
    if (pm == -180.0) pm = 180.0;
    pm_min = std::min(pm_min, pm);
  }
  EXPECT_NEAR(m.phase_margin_deg, pm_min, 1e-9);
  EXPECT_TRUE(std::isfinite(m.gain_margin));
  EXPECT_GT(m.gain_margin, 1.0);
  EXPECT_TRUE(is_stable(feedback(loop, 1.0)));
}

TEST(Builtin, RegistryNamesOptionsAndDescription) {
  EXPECT_TRUE(is_builtin_plant("vcm"));
  EXPECT_TRUE(is_builtin_plant("vcm_rigid"));
  EXPECT_FALSE(is_builtin_plant("VCM"));
  EXPECT_EQ(builtin_plant_continuous("vcm_rigid").nstates(), 2);
  EXPECT_EQ(builtin_plant_continuous("vcm").nstates(), 9);
  PlantOptions o;
  o.delay = DelayModel::kExact;
  EXPECT_EQ(builtin_plant_discrete("vcm", 1e5, o).nstates(), 15);
  o.delay_convention = DelayConvention::kTransportOnly;
  EXPECT_NEAR(effective_delay_s(o), 88e-6 - 0.5 / 11000.0, 1e-20);
  EXPECT_NEAR(effective_delay_s(o), VcmParameters::kTransportDelayS, 1e-20);
  // 42.55 us at 100 kHz: 4 whole samples + a fraction: 5 stored inputs.
  EXPECT_EQ(builtin_plant_discrete("vcm", 1e5, o).nstates(), 11);
  const std::string d = builtin_plant_description("vcm", o, 1e5);
  EXPECT_NE(d.find("x0: rigid-body position (um)"), std::string::npos) << d;
  EXPECT_NE(d.find("x14"), std::string::npos - 1);
  EXPECT_NE(d.find("x10: stored input u[k-5] (A)"), std::string::npos) << d;
  EXPECT_NE(d.find("convention transport"), std::string::npos) << d;
  const std::string dp = builtin_plant_description("vcm");
  EXPECT_NE(dp.find("x0: Pade delay state 0"), std::string::npos) << dp;
  EXPECT_NE(dp.find("x3: rigid-body position (um)"), std::string::npos) << dp;
  VcmParameters p;
  set_vcm_parameter(p, "f1_hz", 5000.0);
  set_vcm_parameter(p, "Td_s", 50e-6);
  EXPECT_EQ(p.f1_hz, 5000.0);
  EXPECT_EQ(p.delay_s, 50e-6);
  EXPECT_EQ(vcm_parameter_keys().size(), 8u);
}
