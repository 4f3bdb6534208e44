// The corrected Lyapunov function (DESIGN.md section 3; the paper's Eqs. 17-21 do not hold as
// printed). On a delay-free rigid body M q'' = u + d with Lambda = Gamma = Q = 0 and a
// disturbance in the span of the z_i, d(t) = -sum_i c*_i z_i(t), the learning law
// dc_i/dt = -K_L z_i s gives, in continuous time,
//   V = 1/2 M s^2 + 1/(2 K_L) sum_i (c_i - c*_i)^2,   dV/dt = -K s^2 <= 0.
// (The sign of d is chosen so that the learned optimum is c*: w~ -> -d.)
//
// Discrete time (DESIGN.md section 2; exact ZOH of the rigid body, simulated here in closed
// form): with v the true velocity at the samples, F_k = u_k + d_k the held force and
// s_k = (q_k - q_{k-1})/dt = (v_{k-1} + v_k)/2 (exact for a constant force over a sample),
//   V_{k+1} - V_k = -K dt s_k^2 + R_k,
//   R_k = 1/2 K_L dt^2 s_k^2 |z_k|^2 + 1/2 dt^2 k F_k (F_k + F_{k-1})     (k = 1/M),
// so the discretisation tolerance per sample is |R_k| <=
//   tol_k = dt^2 (1/2 K_L |z_k|^2 s_k^2 + 1/2 k |F_k| (|F_k| + |F_{k-1}|)),
// O(dt^2) per sample, O(dt) over a fixed time. A law that pairs s with other z (e.g. a phase
// lead), another gain or another order leaves an O(dt) cross term and breaks the bound (checked).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <vector>

#include "smlc/kernel/smlc.hpp"

namespace {

constexpr double kGain = 1.3e8;  // k = 1/M, um/(A s^2)
constexpr double kDt = 1e-5;     // 100 kHz
constexpr double kPi = 3.14159265358979323846;

struct LyapunovRun {
  std::vector<double> v_values;     // V_k
  std::vector<double> dissipation;  // K dt s_k^2
  std::vector<double> z2_s2;        // |z_k|^2 s_k^2
  std::vector<double> force;        // F_k = u_k + d_k, A
  std::vector<double> round_scale;  // sum_i |c_i - c*_i| (|c_i| + |c*_i|) / K_L
  double kl = 0;
};

LyapunovRun simulate(int lead_samples, int periods) {
  smlc::SmlcConfig cfg;
  cfg.K = 2 * kPi * 500.0 / kGain;  // k K = 2 pi 500 = 3142 1/s: the velocity loop bandwidth
  cfg.Lambda = 0;
  cfg.Gamma = 0;
  cfg.Q = 0;
  cfg.N = 20;
  cfg.period_s = 1.0 / 60.0;
  cfg.sp_s = 1.5 * cfg.period_s / cfg.N;
  cfg.KL = 1.0 * cfg.K / (cfg.period_s / cfg.N);  // K_L h / K = 1
  cfg.lead_samples = lead_samples;
  smlc::SlidingModeLearningController<double> c;
  EXPECT_EQ(c.init(cfg, kDt), smlc::InitStatus::kOk);

  std::vector<double> c_star(static_cast<std::size_t>(cfg.N));
  for (int i = 0; i < cfg.N; ++i) {
    const double th = 2 * kPi * i / cfg.N;
    c_star[static_cast<std::size_t>(i)] =
        0.01 * (0.1 + std::sin(th) + 0.5 * std::sin(2 * th) + 0.25 * std::sin(4 * th));
  }
  const double mass = 1.0 / kGain;
  LyapunovRun run;
  run.kl = cfg.KL;
  auto lyapunov = [&](double v) {
    double sum = 0;
    for (int i = 0; i < cfg.N; ++i) {
      const double d = c.coefficients()[i] - c_star[static_cast<std::size_t>(i)];
      sum += d * d;
    }
    return 0.5 * mass * v * v + sum / (2 * cfg.KL);
  };
  double q = 0, v = 0;
  const long total = std::lround(periods * cfg.period_s / kDt);
  std::array<int, 8> idx{};
  std::array<double, 8> z{};
  for (long k = 0; k < total; ++k) {
    run.v_values.push_back(lyapunov(v));
    double scale = 0;
    for (int i = 0; i < cfg.N; ++i) {
      const double ci = c.coefficients()[i], cs = c_star[static_cast<std::size_t>(i)];
      scale += std::abs(ci - cs) * (std::abs(ci) + std::abs(cs)) / cfg.KL;
    }
    run.round_scale.push_back(scale);
    const int n = c.regressor(c.phase_fraction(), idx, z);  // the z the step uses at t_k
    double d = 0, z2 = 0;
    for (int a = 0; a < n; ++a) {
      d -= c_star[static_cast<std::size_t>(idx[a])] * z[a];
      z2 += z[a] * z[a];
    }
    const auto r = c.step(q);  // q_d = 0: e = q
    const double f = r.u + d;
    run.force.push_back(f);
    run.dissipation.push_back(cfg.K * kDt * r.s * r.s);
    run.z2_s2.push_back(z2 * r.s * r.s);
    q = q + kDt * v + 0.5 * kGain * kDt * kDt * f;  // exact ZOH of 1/(M s^2)
    v = v + kGain * kDt * f;
  }
  run.v_values.push_back(lyapunov(v));
  return run;
}

double tolerance(const LyapunovRun& run, std::size_t k) {
  const double f = std::abs(run.force[k]);
  const double f_prev = k > 0 ? std::abs(run.force[k - 1]) : 0.0;
  // Plus rounding: of V itself (a sum of N + 1 squares, 32 ulps of V_k) and of the coefficient
  // updates (each c_i rounded to an ulp moves V by |c_i - c*_i| ulp(c_i) / K_L; 16 of those).
  const double eps = std::numeric_limits<double>::epsilon();
  const double rounding = 32 * eps * run.v_values[k] + 16 * eps * run.round_scale[k];
  return kDt * kDt * (0.5 * run.kl * run.z2_s2[k] + 0.5 * kGain * f * (f + f_prev)) + rounding;
}

TEST(Lyapunov, CorrectedFunctionDecreasesUpToTheDiscretisationTolerance) {
  const LyapunovRun run = simulate(0, 20);
  const double v0 = run.v_values.front();
  double total_tol = 0;
  for (std::size_t k = 0; k + 1 < run.v_values.size(); ++k) {
    const double tol = tolerance(run, k);
    total_tol += tol;
    const double dv = run.v_values[k + 1] - run.v_values[k];
    ASSERT_LE(dv, -run.dissipation[k] + tol)
        << std::setprecision(17) << "k=" << k << " V=" << run.v_values[k] << " dv=" << dv
        << " diss=" << run.dissipation[k] << " tol=" << tol;
    ASSERT_LE(run.v_values[k + 1], run.v_values[k] + tol) << "k=" << k;
  }
  // The tolerance is a small fraction of what learning removes, so the check has teeth.
  EXPECT_LT(total_tol, 1e-2 * v0) << total_tol << " vs V0 " << v0;
  // And V did fall: the coefficients approach c*.
  EXPECT_LT(run.v_values.back(), 0.05 * v0) << run.v_values.back() << " vs " << v0;
}

TEST(Lyapunov, TheBoundFailsForALawThatPairsSWithOtherShapeFunctions) {
  // With a phase lead of 40 samples (beyond the paper's law) V is no longer a Lyapunov function
  // of the sampled loop in this form: the check above must notice.
  const LyapunovRun run = simulate(40, 3);
  int violations = 0;
  for (std::size_t k = 0; k + 1 < run.v_values.size(); ++k) {
    const double tol = tolerance(run, k);
    violations += run.v_values[k + 1] - run.v_values[k] > -run.dissipation[k] + tol;
  }
  EXPECT_GT(violations, 0);
}

}  // namespace
