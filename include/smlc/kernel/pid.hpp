#pragma once
/// The equivalent PD / PID controller of Section 3: u = -K (de/dt + Lambda e [+ Gamma int e]),
/// i.e. K_D = K, K_P = K Lambda, K_I = K Gamma. It evaluates the SMLC's own expression
/// u = w - K s - Q sgn(s) with w = 0 and Q = 0 (DESIGN.md section 2), through the same
/// SlidingSurface, so the SMLC with learning and switching off agrees with it to the bit.
/// Real-time: step() is noexcept, allocation-free, O(1).
#include <cmath>

#include "smlc/kernel/sliding_surface.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc {

struct PidConfig {
  double K = 0.0;          ///< K = K_D, A/(um/s)
  double Lambda = 0.0;     ///< Lambda = K_P/K_D, 1/s
  double Gamma = 0.0;      ///< Gamma = K_I/K_D, 1/s^2 (0: the PD)
  double u_limit_a = 0.0;  ///< actuator limit, A (0 = none); the integral freezes while saturated
};

template <typename Scalar = double>
class PidController {
 public:
  InitStatus init(const PidConfig& c, double sample_time_s) noexcept {
    auto bad = [](double v) { return !std::isfinite(v) || v < 0; };
    if (!(sample_time_s > 0) || !std::isfinite(sample_time_s)) return InitStatus::kBadSampleTime;
    if (bad(c.K) || bad(c.Lambda) || bad(c.Gamma)) return InitStatus::kBadGain;
    if (bad(c.u_limit_a)) return InitStatus::kBadOption;
    cfg_ = c;
    surface_ = SlidingSurface<Scalar>{};
    surface_.lambda = Scalar(c.Lambda);
    surface_.gamma = Scalar(c.Gamma);
    surface_.fs = Scalar(1.0 / sample_time_s);
    surface_.dt = Scalar(sample_time_s);
    k_ = Scalar(c.K);
    limit_ = Scalar(c.u_limit_a);
    has_limit_ = c.u_limit_a > 0;
    u_hold_ = Scalar(0);
    s_hold_ = Scalar(0);
    return InitStatus::kOk;
  }

  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    if (!lanes::is_finite(error_um)) {
      surface_.restart_derivative = true;
      return {u_hold_, s_hold_, Scalar(0), StepStatus::kNonFiniteInput};
    }
    const auto cand = surface_.evaluate(error_um);
    Scalar u = control_law(Scalar(0), k_, cand.s, Scalar(0), lanes::sign(cand.s));
    bool saturated = false;
    if (has_limit_) {
      if (u > limit_) {
        u = limit_;
        saturated = true;
      } else if (u < -limit_) {
        u = -limit_;
        saturated = true;
      }
    }
    surface_.commit(error_um, cand, saturated);
    u_hold_ = u;
    s_hold_ = cand.s;
    return {u, cand.s, Scalar(0), saturated ? StepStatus::kSaturated : StepStatus::kOk};
  }

  void reset() noexcept {
    surface_.reset();
    u_hold_ = Scalar(0);
    s_hold_ = Scalar(0);
  }
  [[nodiscard]] const PidConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const SlidingSurface<Scalar>& surface() const noexcept { return surface_; }
  [[nodiscard]] SlidingSurface<Scalar>& surface() noexcept { return surface_; }

 private:
  PidConfig cfg_{};
  SlidingSurface<Scalar> surface_{};
  Scalar k_{}, limit_{};
  bool has_limit_ = false;
  Scalar u_hold_{}, s_hold_{};
};

}  // namespace smlc
