// Example 02: the SMLC for an n = 2 mechanical system (Eqs. 1-13 in vector form, diagonal gains):
// a two-link planar arm under gravity tracking a periodic joint trajectory q_d(t) of period T.
// The controller sees only the tracking error e = q - q_d; the torque that the trajectory needs
// (M q_d'' + C q_d' + G, the w of Eq. 5) is learned as the feedforward w~ of Eq. (11). The
// per-period RMS of the tracking error falls period by period; the PD with the same K and Lambda
// (the SMLC without learning) keeps its error. Exits non-zero if the error does not fall.
//
// Timing (DESIGN.md section 4): at tick k the joint angles are measured, the controller computes
// u[k], the torque is held over [k dt, (k+1) dt) while the arm is integrated by RK4.
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "smlc/control/validate.hpp"
#include "smlc/plant/two_link_arm.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt = 1e-3;     // 1 kHz controller
constexpr double kPeriod = 2.0;  // T of the trajectory, s
constexpr int kPeriods = 15;

// The desired joint trajectory (rad): periodic with period T, with its derivatives.
struct Reference {
  smlc::TwoLinkArm::Vec2 q, qd;
};
Reference reference(double t) {
  const double w = 2 * kPi / kPeriod;
  Reference r;
  r.q << 0.4 + 0.6 * std::sin(w * t) + 0.15 * std::sin(2 * w * t), 0.9 + 0.5 * std::cos(w * t);
  r.qd << 0.6 * w * std::cos(w * t) + 0.3 * w * std::cos(2 * w * t), -0.5 * w * std::sin(w * t);
  return r;
}

// Runs the closed loop; returns the per-period RMS of |e| (rad).
std::vector<double> run(double learning_gain, bool print) {
  smlc::SmlcConfig cfg;
  cfg.K = 4.0;             // N m per rad/s: K of Eq. (10), the same on both joints
  cfg.Lambda = 12.0;       // 1/s: Lambda of Eq. (8); K_P = K Lambda = 48 N m/rad
  cfg.KL = learning_gain;  // N m per rad: K_L of Eq. (13)
  cfg.N = 40;              // h = T/N = 50 ms = 50 samples
  cfg.period_s = kPeriod;
  cfg.sp_s = 1.5 * kPeriod / cfg.N;
  auto controller = smlc::make_smlc<double, 2>(cfg, kDt, "controllers.smlc");

  const smlc::TwoLinkArm arm;
  smlc::TwoLinkArm::State x;
  const Reference r0 = reference(0.0);
  x << r0.q, r0.qd;  // starts on the trajectory: the error comes from the unknown dynamics
  const long per_period = std::lround(kPeriod / kDt);
  std::vector<double> rms;
  double sum_sq = 0;
  for (long k = 0; k < kPeriods * per_period; ++k) {
    const Reference r = reference(static_cast<double>(k) * kDt);
    const smlc::TwoLinkArm::Vec2 e = x.head<2>() - r.q;
    std::array<double, 2> u{};
    if (controller.step({e(0), e(1)}, u) != smlc::StepStatus::kOk) return {};
    arm.step(x, smlc::TwoLinkArm::Vec2(u[0], u[1]), kDt, 4);
    sum_sq += e.squaredNorm();
    if ((k + 1) % per_period == 0) {
      rms.push_back(std::sqrt(sum_sq / static_cast<double>(per_period)));
      sum_sq = 0;
      if (print) {
        std::printf("  period %2zu: tracking error RMS %.6f rad\n", rms.size(), rms.back());
      }
    }
  }
  return rms;
}

}  // namespace

int main() {
  std::puts("Two-link arm, 1 kHz, T = 2 s, N = 40, sp = 1.5 h");
  std::puts("PD (the SMLC with K_L = 0):");
  const std::vector<double> pd = run(0.0, true);
  std::puts("SMLC (K_L = 60 N m/rad):");
  const std::vector<double> smlc_rms = run(60.0, true);
  if (pd.size() != kPeriods || smlc_rms.size() != kPeriods) {
    std::fprintf(stderr, "a run stopped early\n");
    return 1;
  }
  // The claim: the error falls period by period (every period below the one before, after
  // the first) and ends far below the PD's.
  bool falls = true;
  for (std::size_t j = 1; j < smlc_rms.size(); ++j) falls = falls && smlc_rms[j] < smlc_rms[j - 1];
  const double ratio = smlc_rms.back() / pd.back();
  std::printf("last period: SMLC %.6f rad, PD %.6f rad (ratio %.4f)\n", smlc_rms.back(), pd.back(),
              ratio);
  if (!falls) {
    std::fprintf(stderr, "FAILED: the SMLC tracking error did not fall period by period\n");
    return 1;
  }
  if (!(ratio < 0.05)) {
    std::fprintf(stderr, "FAILED: the SMLC error is not below 5 %% of the PD's\n");
    return 1;
  }
  std::puts("ok: the tracking error falls period by period");
  return 0;
}
