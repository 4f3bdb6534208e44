#pragma once
/// The closed-loop harness: the one implementation of the simulator's timing convention
/// (DESIGN.md section 4, docs/simulator.md). At controller tick k (t_k = k dt):
///   1. the plant output q[k] = C x is read (strictly proper plant: nothing of u[k] in it);
///   2. the sensor measures it: y[k] = quantise(q[k] + n[k]) delayed by D whole samples
///      (D = 0: y[k] from q[k]); before D samples have passed the sensor reads 0;
///   3. the controller computes u[k] from the error e_m[k] = y[k] - q_d[k];
///   4. the actuator clamps u[k] to its limit (if any) and holds u[k] + d[k] (the disturbance
///      sampled at t_k) over [t_k, t_k + dt) (ZOH);
///   5. the plant advances by dt: `substeps` plant steps of dt/substeps with that held input
///      (plant rate = an integer multiple of the controller rate).
/// The true error (what metrics report) is e[k] = q[k] - q_d[k], not the measurement.
///
/// Everything here is templated on the plant and the controller: no virtual call, no
/// std::function and no allocation per sample. A plant is any type with
///   double output() const;  void step(double u, double dt);  void reset();
/// a controller any type with StepResult<double> step(double e) and reset() (PidController,
/// SlidingModeLearningController<double, 1>), optionally change_period(double).
/// Real-time: tick() and run_block() are noexcept and allocation-free.
#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <span>

#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/modal_stepper.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc::sim {

/// A plant the harness can drive: output() = q[k] before this tick's input, step(u, dt)
/// advances dt with u held.
template <typename P>
concept PlantModel = requires(P p, const P& cp, double u) {
  { cp.output() } -> std::convertible_to<double>;
  p.step(u, u);
  p.reset();
};

/// A controller the harness can drive.
template <typename C>
concept ControllerModel = requires(C c, double e) {
  { c.step(e) } -> std::same_as<StepResult<double>>;
  c.reset();
};

/// A discrete LTI plant (SISO, strictly proper: y = C x) on one of the kernel's steppers:
/// the dense DiscreteLtiStepper (init()), or, after use_modal(), the block-diagonal
/// ModalLtiStepper of the same system (about a third of the arithmetic per sample; the
/// simulator's default when smlc::modal_form() succeeds, sim::init_lti_plant()). Both are
/// fixed-size, fixed-order scalar arithmetic (same bits for a given build); they differ from
/// each other in the last bits (another rounding of the same system).
template <int MaxStates = 16>
class LtiPlant {
 public:
  using Stepper = DiscreteLtiStepper<double, MaxStates, 1, 1>;
  using Modal = ModalLtiStepper<double, (MaxStates + 1) / 2>;
  using Form = typename Modal::Form;
  /// Copies A, B, C (D must be zero; the caller checks) into the dense stepper and uses it.
  /// Returns false when too large.
  template <typename MatA, typename MatB, typename MatC, typename MatD>
  bool init(const MatA& a, const MatB& b, const MatC& c, const MatD& d) noexcept {
    modal_ = false;
    return stepper_.init(a, b, c, d);
  }
  /// Uses the modal stepper with the form f of the system given to init() (the caller made f
  /// with smlc::modal_form() from the same matrices). The state restarts at zero. Returns false
  /// (nothing changed) when f does not fit or its state count differs from init()'s.
  bool use_modal(const Form& f) noexcept {
    if (f.states != stepper_.states() || !modal_stepper_.set_lane(f)) return false;
    v_ = f.v;
    v_inv_ = f.v_inv;
    modal_ = true;
    return true;
  }
  /// Whether the modal stepper runs.
  [[nodiscard]] bool modal() const noexcept { return modal_; }
  /// q = C x, read from the stepper's output prediction (C A) x + (C B) u once it has stepped
  /// (predicted_output() of either stepper: the same sum in another rounding, off the serial
  /// path from u[k] to q[k+1]); C x itself after init, reset or set_state().
  [[nodiscard]] double output() const noexcept {
    return modal_ ? modal_stepper_.predicted_output() : stepper_.predicted_output();
  }
  /// One plant step; dt is the plant's own (fixed at discretisation) and is not used.
  void step(double u, double /*dt*/) noexcept {
    if (modal_) {
      modal_stepper_.step(u);
    } else {
      stepper_.step(u);
    }
  }
  void reset() noexcept {
    stepper_.reset();
    modal_stepper_.reset();
  }
  [[nodiscard]] int states() const noexcept { return stepper_.states(); }
  /// Sets the state x in the original coordinates (x.size() <= states(); the rest zero).
  /// Modal: z = V^-1 x. Real-time: yes (O(n^2)).
  void set_state(std::span<const double> x) noexcept {
    const int n = states();
    std::array<double, MaxStates> full{};
    for (std::size_t i = 0; i < x.size() && i < static_cast<std::size_t>(n); ++i) full[i] = x[i];
    if (!modal_) {
      stepper_.state() = full;
      return;
    }
    for (int b = 0; b < modal_stepper_.blocks(); ++b) {
      for (int s = 0; s < 2; ++s) {
        double z = 0.0;
        for (int i = 0; i < n; ++i) z += v_inv_[2 * b + s][i] * full[i];
        modal_stepper_.set_modal_state(b, s, z);
      }
    }
  }
  /// The state in the original coordinates (modal: x = V z). Real-time: yes (O(n^2)).
  void get_state(std::span<double> x) const noexcept {
    const int n = std::min<int>(states(), static_cast<int>(x.size()));
    for (int i = 0; i < n; ++i) {
      if (!modal_) {
        x[i] = stepper_.state()[i];
        continue;
      }
      double v = 0.0;
      for (int b = 0; b < modal_stepper_.blocks(); ++b) {
        for (int s = 0; s < 2; ++s) v += v_[i][2 * b + s] * modal_stepper_.modal_state(b, s);
      }
      x[i] = v;
    }
  }

 private:
  Stepper stepper_{};
  Modal modal_stepper_{};
  bool modal_ = false;
  std::array<std::array<double, Form::kMaxStates>, Form::kMaxStates> v_{}, v_inv_{};
};

/// Largest whole-sample sensor delay.
inline constexpr int kMaxSensorDelaySamples = 63;

/// Sensor: quantisation to a resolution and a whole-sample delay (noise is added by the caller,
/// from its own seeded generator, before quantisation).
struct SensorConfig {
  friend bool operator==(const SensorConfig&, const SensorConfig&) = default;
  double resolution_um = 0.0;  ///< quantisation step (mid-tread: r floor(y/r + 1/2)); 0 = none
  int delay_samples = 0;       ///< whole-sample measurement delay D, 0..kMaxSensorDelaySamples
};

/// Actuator: a current limit on the controller's command (the input disturbance is added
/// after the limit: it is a force on the plant, not a command through the amplifier).
struct ActuatorConfig {
  friend bool operator==(const ActuatorConfig&, const ActuatorConfig&) = default;
  double limit_a = 0.0;  ///< |u| <= limit_a, A; 0 = no limit
};

/// Why a controller's loop was stopped.
enum class DivergenceCause : std::uint8_t {
  kNone = 0,
  kNonFinite = 1,  ///< the error or the command turned NaN/inf
  kBound = 2,      ///< |e| exceeded the divergence bound
};
constexpr const char* to_string(DivergenceCause c) noexcept {
  switch (c) {
    case DivergenceCause::kNone:
      return "none";
    case DivergenceCause::kNonFinite:
      return "non_finite";
    case DivergenceCause::kBound:
      return "bound";
  }
  return "unknown";
}

/// Values of one tick.
struct TickValues {
  double e_um = 0;  ///< true error q[k] - q_d[k]
  double u_a = 0;   ///< controller command after the actuator limit (without d)
  double w_a = 0;   ///< learned feedforward w~ (0 for PD/PID)
  double s = 0;     ///< sliding variable s, um/s
  double y_um = 0;  ///< the measurement the controller used (after noise, quantiser, delay)
  StepStatus status = StepStatus::kOk;
};

/// One closed loop: plant + controller + sensor + actuator, with its divergence state.
template <PlantModel Plant, ControllerModel Controller>
struct ClosedLoop {
  Plant plant{};
  Controller controller{};
  int substeps = 1;            ///< plant steps per controller sample
  double plant_dt_s = 0.0;     ///< dt / substeps (passed to Plant::step)
  double limit_a = 0.0;        ///< actuator limit (0 = none)
  double resolution_um = 0.0;  ///< sensor quantisation (0 = none)
  double inv_resolution = 0.0;
  int delay = 0;  ///< sensor delay, samples
  int ring_pos = 0;
  std::array<double, kMaxSensorDelaySamples + 1> ring{};
  double bound_um = std::numeric_limits<double>::max();  ///< |e| above this: diverged

  // divergence
  bool running = true;
  std::int64_t diverged_tick = -1;
  DivergenceCause cause = DivergenceCause::kNone;

  /// Sets the sensor and actuator from their configs (no validation: the caller validates).
  void configure(const SensorConfig& s, const ActuatorConfig& a, int plant_substeps,
                 double sample_time_s) noexcept {
    resolution_um = s.resolution_um;
    inv_resolution = s.resolution_um > 0 ? 1.0 / s.resolution_um : 0.0;
    delay = s.delay_samples;
    limit_a = a.limit_a;
    substeps = plant_substeps;
    plant_dt_s = sample_time_s / plant_substeps;
    ring.fill(0.0);
    ring_pos = 0;
  }

  /// The sensor: quantise q + n, then delay by `delay` samples.
  [[nodiscard]] double measure(double q_plus_noise) noexcept {
    double y = q_plus_noise;
    if (resolution_um > 0) y = resolution_um * std::floor(y * inv_resolution + 0.5);
    if (delay == 0) return y;
    ring[ring_pos] = y;
    int out = ring_pos - delay;
    if (out < 0) out += kMaxSensorDelaySamples + 1;
    ring_pos = ring_pos == kMaxSensorDelaySamples ? 0 : ring_pos + 1;
    return ring[out];
  }

  /// One controller tick (steps 1-5 above). d: input disturbance at t_k (A); n: additive
  /// measurement signal at t_k (um; NaN = dropout); ref: q_d[k] (um).
  /// fast: null, or `substeps` values added to the plant input at the plant rate (force noise
  /// and input-side shaped noise at Ts/substeps: value i over substep i).
  /// A controller with step_substep(j) (a chain with blocks after it at the plant rate,
  /// kernel/lti_controller.hpp) is asked for the command of substeps j = 1..substeps-1 (its
  /// input e held); the actuator limit applies to each. Without it, u[k] is held over the
  /// substeps (ZOH at the controller rate).
  TickValues tick(double d, double n, double ref, const double* fast = nullptr) noexcept {
    return tick_with(d, n, ref, fast, [this](double e) { return controller.step(e); });
  }

  /// tick() with the controller's step given (run_block passes the SMLC's step_fixed, its
  /// dispatch taken once per block: the same code as step() takes, so the same bits).
  template <typename Step>
  [[gnu::always_inline]] inline TickValues tick_with(double d, double n, double ref,
                                                     const double* fast, Step&& step) noexcept {
    const double q = plant.output();
    const double y = measure(q + n);
    const StepResult<double> r = step(y - ref);
    double u = r.u;
    if (limit_a > 0) u = std::clamp(u, -limit_a, limit_a);
    const double applied = u + d;
    if constexpr (requires { controller.step_substep(1); }) {
      plant.step(fast ? applied + fast[0] : applied, plant_dt_s);
      for (int i = 1; i < substeps; ++i) {
        double ui = command_of(controller.step_substep(i));
        if (limit_a > 0) ui = std::clamp(ui, -limit_a, limit_a);
        plant.step(fast ? ui + d + fast[i] : ui + d, plant_dt_s);
      }
    } else {
      if (fast) {
        for (int i = 0; i < substeps; ++i) plant.step(applied + fast[i], plant_dt_s);
      } else {
        for (int i = 0; i < substeps; ++i) plant.step(applied, plant_dt_s);
      }
    }
    return {q - ref, u, r.w, r.s, y, r.status};
  }

  /// The command of a step_substep() result (a StepResult or a plain value).
  template <typename R>
  static double command_of(const R& r) noexcept {
    if constexpr (requires { r.u; }) {
      return static_cast<double>(r.u);
    } else {
      return static_cast<double>(r);
    }
  }

  /// Checks one tick's values: returns false (and records the cause) when the loop diverged.
  bool check(const TickValues& v, std::int64_t k) noexcept {
    constexpr double kMax = std::numeric_limits<double>::max();
    const double ae = std::abs(v.e_um);
    if (ae <= bound_um && std::abs(v.u_a) <= kMax) return true;
    running = false;
    diverged_tick = k;
    const bool finite = ae <= kMax && std::abs(v.u_a) <= kMax;
    cause = finite ? DivergenceCause::kBound : DivergenceCause::kNonFinite;
    return false;
  }
};

/// Per-tick output buffers of a block (any may be null: not wanted).
struct BlockOutputs {
  double* e_um = nullptr;
  double* u_a = nullptr;
  double* w_a = nullptr;
  double* s = nullptr;
  double* y_um = nullptr;
  std::int64_t nonfinite_measurements = 0;  ///< ticks the controller reported kNonFiniteInput
  std::int64_t saturated = 0;               ///< ticks the kernel reported kSaturated
};

namespace detail {

// run_block's ticks with the controller's step given.
template <PlantModel Plant, ControllerModel Controller, typename Step>
std::int64_t run_ticks(ClosedLoop<Plant, Controller>& loop, std::int64_t k0, std::int64_t n,
                       const double* d, const double* meas, const double* ref, BlockOutputs& out,
                       const double* fast, Step step) noexcept {
  for (std::int64_t i = 0; i < n; ++i) {
    const TickValues v = loop.tick_with(d ? d[i] : 0.0, meas ? meas[i] : 0.0, ref ? ref[i] : 0.0,
                                        fast ? fast + i * loop.substeps : nullptr, step);
    if (!loop.check(v, k0 + i)) return i;
    if (out.e_um) out.e_um[i] = v.e_um;
    if (out.u_a) out.u_a[i] = v.u_a;
    if (out.w_a) out.w_a[i] = v.w_a;
    if (out.s) out.s[i] = v.s;
    if (out.y_um) out.y_um[i] = v.y_um;
    out.nonfinite_measurements += v.status == StepStatus::kNonFiniteInput;
    out.saturated += v.status == StepStatus::kSaturated;
  }
  return n;
}

// The SMLC's table path with K active functions and the plain law, stepped without step()'s
// dispatch (it cannot change within a block: only init() and change_period() change it).
template <int K, PlantModel Plant, ControllerModel Controller>
std::int64_t run_fixed(ClosedLoop<Plant, Controller>& loop, std::int64_t k0, std::int64_t n,
                       const double* d, const double* meas, const double* ref, BlockOutputs& out,
                       const double* fast) noexcept {
  Controller& c = loop.controller;
  return run_ticks(loop, k0, n, d, meas, ref, out, fast,
                   [&c](double e) { return c.template step_fixed<K, true>(e); });
}

}  // namespace detail

/// Runs ticks k0 .. k0 + n - 1 of one loop on block inputs d, meas (n values each; either may
/// be null for zeros) and ref (null: q_d = 0); fast: null, or n x substeps plant-rate input
/// values (tick i's at fast + i substeps). Stops at the first diverged tick; returns the
/// number of ticks completed (those whose values are valid; a diverged tick is not counted).
/// Real-time: yes.
/// The SMLC's dispatch on its active count is taken once per block, not per tick.
template <PlantModel Plant, ControllerModel Controller>
std::int64_t run_block(ClosedLoop<Plant, Controller>& loop, std::int64_t k0, std::int64_t n,
                       const double* d, const double* meas, const double* ref, BlockOutputs& out,
                       const double* fast = nullptr) noexcept {
  if (!loop.running) return 0;
  if constexpr (requires(Controller & c) {
                  c.fixed_active();
                  c.plain_law();
                  c.template step_fixed<1, true>(0.0);
                }) {
    if (loop.controller.plain_law()) {
      switch (loop.controller.fixed_active()) {
        case 1:
          return detail::run_fixed<1>(loop, k0, n, d, meas, ref, out, fast);
        case 2:
          return detail::run_fixed<2>(loop, k0, n, d, meas, ref, out, fast);
        case 3:
          return detail::run_fixed<3>(loop, k0, n, d, meas, ref, out, fast);
        case 4:
          return detail::run_fixed<4>(loop, k0, n, d, meas, ref, out, fast);
        default:  // wider windows and the closed form: step()'s own dispatch
          break;
      }
    }
  }
  Controller& c = loop.controller;
  return detail::run_ticks(loop, k0, n, d, meas, ref, out, fast,
                           [&c](double e) { return c.step(e); });
}

}  // namespace smlc::sim
