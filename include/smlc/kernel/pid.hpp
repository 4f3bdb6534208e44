#pragma once
/// The equivalent PD / PID controller of Section 3: u = -K (de/dt + Lambda e [+ Gamma int e]),
/// i.e. K_D = K, K_P = K Lambda, K_I = K Gamma. It evaluates the SMLC's own expression
/// u = w - K s - Q sgn(s) with w = 0 and Q = 0 (DESIGN.md section 2), through the same
/// SlidingSurface, so the SMLC with learning and switching off agrees with it to the bit.
/// Real-time: step() is noexcept, allocation-free, O(1).
#include <cmath>
#include <span>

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
    has_limit_ = c.u_limit_a > 0;
    for (int lane = 0; lane < lanes::width_v<Scalar>; ++lane) set_gains(lane, c, sample_time_s);
    u_hold_ = Scalar(0);
    s_hold_ = Scalar(0);
    return InitStatus::kOk;
  }

  /// Sets up a SIMD-lane controller (Scalar = Lanes<double, W>, smlc/kernel/simd_lanes.hpp):
  /// lane l runs configs[l]. Returns kBadOption (nothing changed) when configs.size() != W or
  /// when the lanes differ in whether a limit is set; otherwise as init(). Lane l then gives
  /// the same bits as a scalar controller initialised with configs[l]. Real-time: no.
  InitStatus init_lanes(std::span<const PidConfig> configs, double sample_time_s) noexcept {
    if (configs.size() != static_cast<std::size_t>(lanes::width_v<Scalar>)) {
      return InitStatus::kBadOption;
    }
    for (const PidConfig& c : configs) {
      PidController<double> probe;
      const InitStatus st = probe.init(c, sample_time_s);
      if (st != InitStatus::kOk) return st;
      if ((c.u_limit_a > 0) != (configs[0].u_limit_a > 0)) return InitStatus::kBadOption;
    }
    (void)init(configs[0], sample_time_s);
    for (int lane = 0; lane < lanes::width_v<Scalar>; ++lane) {
      set_gains(lane, configs[static_cast<std::size_t>(lane)], sample_time_s);
    }
    return InitStatus::kOk;
  }

  /// One sample. With SIMD lanes, a lane with a non-finite input holds its output while the
  /// others run the law, selected per lane (same bits as scalar). Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const Mask finite = lanes::is_finite(error_um);
    if (lanes::none(finite)) {
      surface_.restart_derivative = true;
      return {u_hold_, s_hold_, Scalar(0), lanes::make_status(Mask(false), Mask(false))};
    }
    const auto cand = surface_.evaluate(error_um);
    Scalar u = control_law(Scalar(0), k_, cand.s, Scalar(0), lanes::sign(cand.s));
    Mask saturated = false;
    if (has_limit_) {
      const Mask over = u > limit_;
      const Mask under = u < -limit_;
      u = lanes::select(over, limit_, lanes::select(under, -limit_, u));
      saturated = over | under;
    }
    surface_.commit(error_um, cand, saturated, finite);
    u_hold_ = lanes::select(finite, u, u_hold_);
    s_hold_ = lanes::select(finite, cand.s, s_hold_);
    return {u_hold_, s_hold_, Scalar(0), lanes::make_status(finite, saturated)};
  }

  void reset() noexcept {
    surface_.reset();
    u_hold_ = Scalar(0);
    s_hold_ = Scalar(0);
  }
  [[nodiscard]] const PidConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] const SlidingSurface<Scalar>& surface() const noexcept { return surface_; }
  [[nodiscard]] SlidingSurface<Scalar>& surface() noexcept { return surface_; }
  /// u and s of the last good sample (held on a non-finite input), for saving the state.
  [[nodiscard]] Scalar u_hold() const noexcept { return u_hold_; }
  [[nodiscard]] Scalar s_hold() const noexcept { return s_hold_; }
  /// Restores the held u and s (with surface(), the whole state). Real-time: yes.
  void set_holds(Scalar u_hold, Scalar s_hold) noexcept {
    u_hold_ = u_hold;
    s_hold_ = s_hold;
  }

 private:
  using Mask = lanes::mask_t<Scalar>;

  // Lane `lane` of every gain from c (the same expressions for every Scalar).
  void set_gains(int lane, const PidConfig& c, double sample_time_s) noexcept {
    lanes::set_lane(surface_.lambda, lane, c.Lambda);
    lanes::set_lane(surface_.gamma, lane, c.Gamma);
    lanes::set_lane(surface_.fs, lane, 1.0 / sample_time_s);
    lanes::set_lane(surface_.dt, lane, sample_time_s);
    lanes::set_lane(k_, lane, c.K);
    lanes::set_lane(limit_, lane, c.u_limit_a);
  }

  PidConfig cfg_{};
  SlidingSurface<Scalar> surface_{};
  Scalar k_{}, limit_{};
  bool has_limit_ = false;
  Scalar u_hold_{}, s_hold_{};
};

}  // namespace smlc
