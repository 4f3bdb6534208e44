// Example 01: the SMLC kernel in a few lines. A rigid-body servo (the VCM's nominal model
// k/s^2, k = 1.3e8 um/(A s^2)) at 100 kHz suffers the periodic input disturbance of Eq. (23)
// at 60 Hz. The PD (Section 3's equivalent controller) leaves a periodic error; the SMLC with the
// same K and Lambda learns the disturbance as its feedforward w~ and removes it. Also shown:
// validation that names every problem, the regressor z_i(t), and a non-finite sample.
// Exits non-zero if the SMLC does not beat the PD by a factor of 20 within 10 periods.
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include "smlc/control/validate.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-5;     // 100 kHz
constexpr double kF0 = 60.0;     // disturbance fundamental, Hz
constexpr double kGain = 1.3e8;  // k of Eq. (22), um/(A s^2)
constexpr int kPeriods = 10;

double disturbance_a(double t) {  // Eq. (23)
  const double th = 2 * kPi * kF0 * t;
  return 0.01 * (0.1 + std::sin(th) + 0.5 * std::sin(2 * th) + 0.25 * std::sin(4 * th));
}

// Runs the loop with a controller `step(e) -> u`; returns the per-period error RMS (um).
template <typename Controller>
std::vector<double> run(Controller& c) {
  double q = 0, v = 0;  // rigid body: position um, velocity um/s
  std::vector<double> rms;
  double sum = 0;
  long in_period = 0;
  int period = 1;
  const long total = static_cast<long>(std::ceil(kPeriods / (kF0 * kDt)));
  for (long k = 0; k < total; ++k) {
    const double t = static_cast<double>(k) * kDt;
    const double e = q;  // q_d = 0: track following
    const double u = c.step(e).u + disturbance_a(t);
    // Exact ZOH of k/s^2 over one sample.
    q = q + kDt * v + 0.5 * kGain * kDt * kDt * u;
    v = v + kGain * kDt * u;
    sum += e * e;
    ++in_period;
    // Learning period j holds the samples ceil((j-1) fs T) <= k < ceil(j fs T) (DESIGN.md).
    if (k + 1 == static_cast<long>(std::ceil(period / (kF0 * kDt)))) {
      rms.push_back(std::sqrt(sum / static_cast<double>(in_period)));
      sum = 0;
      in_period = 0;
      ++period;
    }
  }
  return rms;
}

}  // namespace

int main() {
  // 1. Validation: every problem at once, each with its key, value and rule.
  smlc::SmlcConfig bad;
  bad.N = 1;
  bad.period_s = -1;
  bad.K = std::numeric_limits<double>::quiet_NaN();
  try {
    (void)smlc::make_smlc(bad, kDt, "controllers.smlc");
  } catch (const std::invalid_argument& e) {
    std::printf("validation:\n%s\n\n", e.what());
  }

  // 2. The gains: PD crossover near 700 Hz on k/s^2 (K k ~ omega_c), Lambda = omega_c / 3;
  //    learning gain on the natural scale K_L h / K ~ 1.5 (DESIGN.md section 3).
  smlc::SmlcConfig cfg;
  cfg.K = 2 * kPi * 700.0 / kGain;  // A/(um/s)
  cfg.Lambda = 2 * kPi * 700.0 / 3;
  cfg.N = 25;
  cfg.period_s = 1.0 / kF0;
  cfg.sp_s = 1.5 * cfg.period_s / cfg.N;
  cfg.KL = 1.5 * cfg.K / (cfg.period_s / cfg.N);
  auto learner = smlc::make_smlc(cfg, kDt, "controllers.smlc");
  auto pd = smlc::make_pid(smlc::PidConfig{cfg.K, cfg.Lambda, 0.0, 0.0}, kDt, "controllers.pd");
  std::printf("SMLC: N = %d, T = %.6f s, sp = %.3g s, %d shape functions per step, z %s\n", cfg.N,
              cfg.period_s, cfg.sp_s, learner.active_count(),
              learner.uses_table() ? "tabulated per sample phase" : "in closed form");

  // 3. The regressor at a phase: z_i(t) for the shape functions the kernel window overlaps.
  std::array<int, 8> idx{};
  std::array<double, 8> z{};
  const int n = learner.regressor(0.5, idx, z);
  std::printf("z at t = T/2:");
  for (int a = 0; a < n; ++a) std::printf(" z_%d = %.4f", idx[a], z[a]);
  std::printf("\n\n");

  // 4. The closed loop, PD and SMLC.
  const std::vector<double> pd_rms = run(pd);
  const std::vector<double> smlc_rms = run(learner);
  std::printf("period  PD RMS (um)  SMLC RMS (um)\n");
  for (std::size_t j = 0; j < smlc_rms.size(); ++j) {
    std::printf("%6zu  %11.6f  %13.6f\n", j + 1, pd_rms[j], smlc_rms[j]);
  }

  // 5. A non-finite measurement: the learned state is kept, the output stays safe.
  const auto r = learner.step(std::numeric_limits<double>::quiet_NaN());
  std::printf("\nNaN sample: status %s, safe output u = %.6g A (learned feedforward %.6g A)\n",
              smlc::to_string(r.status), r.u, r.w);

  const double ratio = smlc_rms.back() / pd_rms.back();
  std::printf("last period: SMLC / PD = %.5f\n", ratio);
  if (!(ratio < 0.05) || r.status != smlc::StepStatus::kNonFiniteInput || !std::isfinite(r.u)) {
    std::fprintf(stderr, "FAILED: the SMLC did not remove the periodic error\n");
    return 1;
  }
  return 0;
}
