#pragma once
/// Adaptive feedforward cancellation (AFC) of selected harmonics (Messner, Kempf & Tomizuka's
/// basis-function learning with sinusoids; Bodson, Sacks & Khosla 1994 for its LTI equivalent),
/// as a real-time kernel block (issue 14).
///
/// For each selected harmonic h (order n_h, omega_h = 2 pi n_h / T) with gain mu_h and phase
/// compensation phi_h (= arg G(e^{j omega_h dt}), G the loop's map from w to e):
///   w[k]      = sum_h a_h[k] cos(theta_h) + b_h[k] sin(theta_h),   theta_h = omega_h t_k
///   a_h[k+1]  = a_h[k] - mu_h e[k] cos(theta_h + phi_h)
///   b_h[k+1]  = b_h[k] - mu_h e[k] sin(theta_h + phi_h)
/// (the coefficients before the update give w[k]). The phase theta_h comes from the PhaseClock
/// of T (the integer sample count, as the SMLC's), reduced to one turn before the cosine. The
/// law is the LTI filter w = -sum_h mu_h H_h(z) e with H_h(z) = sum_{n>=1} cos(omega_h n dt -
/// phi_h) z^-n; on a loop G its per-sample pole near e^{j omega_h dt} is about
/// e^{j omega_h dt} (1 - mu_h |G_h| / 2) when phi_h = arg G_h (analysis/afc.hpp computes it
/// exactly). Order 0 (the bias): w = a_0, a_0 <- a_0 - mu_0 cos(phi_0) e (phi_0 is 0 or pi).
/// Non-finite e: w is output as learned, nothing is learned from it, status kNonFiniteInput.
/// No allocation at all (fixed capacity kMaxAfcHarmonics); step() is O(harmonics).
#include <array>
#include <cmath>
#include <cstdint>

#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/phase_clock.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc {

inline constexpr int kMaxAfcHarmonics = 32;

struct AfcHarmonic {
  int order = 1;         ///< n_h >= 0: the harmonic n_h / T
  double mu = 0;         ///< adaptation gain mu_h (w and e in the loop's units)
  double phase_rad = 0;  ///< phase compensation phi_h, rad
};

struct AfcConfig {
  double period_s = 0;  ///< T
  int count = 0;        ///< harmonics used, 1..kMaxAfcHarmonics
  std::array<AfcHarmonic, kMaxAfcHarmonics> harmonics{};
};

/// Checks a configuration: T > 0, 1 <= count <= kMaxAfcHarmonics, orders >= 0, distinct and below
/// the Nyquist frequency (n_h / T < 1 / (2 dt)), mu_h finite and >= 0, phi_h finite. Never
/// throws. Real-time: no.
inline InitStatus check_config(const AfcConfig& c, double sample_time_s) noexcept {
  if (!(sample_time_s > 0) || !std::isfinite(sample_time_s)) return InitStatus::kBadSampleTime;
  if (!(c.period_s > 0) || !std::isfinite(c.period_s)) return InitStatus::kBadPeriod;
  if (c.count < 1 || c.count > kMaxAfcHarmonics) return InitStatus::kBadBasis;
  for (int i = 0; i < c.count; ++i) {
    const AfcHarmonic& h = c.harmonics[static_cast<std::size_t>(i)];
    if (h.order < 0 || !(2.0 * h.order * sample_time_s < c.period_s)) return InitStatus::kBadBasis;
    for (int j = 0; j < i; ++j) {
      if (c.harmonics[static_cast<std::size_t>(j)].order == h.order) return InitStatus::kBadBasis;
    }
    if (!std::isfinite(h.mu) || h.mu < 0) return InitStatus::kBadGain;
    if (!std::isfinite(h.phase_rad)) return InitStatus::kBadOption;
  }
  return InitStatus::kOk;
}

template <typename Scalar = double>
class AdaptiveFeedforwardController {
 public:
  /// Sets up. On failure the controller is unchanged. Real-time: no (no allocation either).
  InitStatus init(const AfcConfig& config, double sample_time_s) noexcept {
    const InitStatus st = check_config(config, sample_time_s);
    if (st != InitStatus::kOk) return st;
    PhaseClock clock;
    if (!clock.init(sample_time_s, config.period_s)) return InitStatus::kBadPeriod;
    cfg_ = config;
    dt_ = sample_time_s;
    clock_ = clock;
    for (int i = 0; i < cfg_.count; ++i) {
      cos_phi_[static_cast<std::size_t>(i)] =
          std::cos(cfg_.harmonics[static_cast<std::size_t>(i)].phase_rad);
      sin_phi_[static_cast<std::size_t>(i)] =
          std::sin(cfg_.harmonics[static_cast<std::size_t>(i)].phase_rad);
    }
    reset();
    return InitStatus::kOk;
  }

  /// One sample: e in the loop's unit; returns w in .u and .w, e in .s. Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const Mask finite = lanes::is_finite(error_um);
    const Scalar e = lanes::select(finite, error_um, Scalar(0));
    const double f = clock_.fraction();
    Scalar w(0);
    for (int i = 0; i < cfg_.count; ++i) {
      const auto u = static_cast<std::size_t>(i);
      const AfcHarmonic& h = cfg_.harmonics[u];
      double turns = static_cast<double>(h.order) * f;
      turns -= std::floor(turns);
      const double th = 6.28318530717958647692 * turns;
      const double c = std::cos(th), s = std::sin(th);
      w = w + a_[u] * Scalar(c) + b_[u] * Scalar(s);
      const Scalar g = Scalar(h.mu) * e;
      a_[u] = a_[u] - g * Scalar(c * cos_phi_[u] - s * sin_phi_[u]);
      if (h.order != 0) b_[u] = b_[u] - g * Scalar(s * cos_phi_[u] + c * sin_phi_[u]);
    }
    clock_.advance();
    return {w, error_um, w, lanes::make_status(finite, Mask(false))};
  }

  /// Zeroes the coefficients and the phase.
  void reset() noexcept {
    a_.fill(Scalar(0));
    b_.fill(Scalar(0));
    clock_.reset();
  }

  // --- learned state, for saving and restoring: the coefficients and the clock are all of it
  [[nodiscard]] std::array<Scalar, kMaxAfcHarmonics>& cos_coefficients() noexcept { return a_; }
  [[nodiscard]] std::array<Scalar, kMaxAfcHarmonics>& sin_coefficients() noexcept { return b_; }
  [[nodiscard]] const std::array<Scalar, kMaxAfcHarmonics>& cos_coefficients() const noexcept {
    return a_;
  }
  [[nodiscard]] const std::array<Scalar, kMaxAfcHarmonics>& sin_coefficients() const noexcept {
    return b_;
  }
  [[nodiscard]] PhaseClock& clock() noexcept { return clock_; }
  [[nodiscard]] const PhaseClock& clock() const noexcept { return clock_; }
  [[nodiscard]] const AfcConfig& config() const noexcept { return cfg_; }
  /// Bytes of learned state (two coefficients per harmonic).
  [[nodiscard]] std::size_t memory_bytes() const noexcept {
    return 2 * static_cast<std::size_t>(cfg_.count) * sizeof(Scalar);
  }

 private:
  using Mask = lanes::mask_t<Scalar>;
  AfcConfig cfg_{};
  double dt_ = 1.0;
  PhaseClock clock_{};
  std::array<double, kMaxAfcHarmonics> cos_phi_{}, sin_phi_{};
  std::array<Scalar, kMaxAfcHarmonics> a_{}, b_{};
};

}  // namespace smlc
