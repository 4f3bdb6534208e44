#pragma once
/// The linear feedback loop of a controller on a discrete plant: the PD/PID of Section 3 (and
/// the SMLC's linear part: w~ = 0, Q = 0) as a discrete transfer function with the pinned
/// discrete-time conventions of DESIGN.md section 2, the loop, its sensitivities and margins.
///
///   u[k] = -C(z) y[k],  C(z) = K ((1 - z^-1)/dt + Lambda + Gamma dt / (1 - z^-1))
///   L(z) = C(z) z^-D Pd(z)         (D: whole-sample sensor delay)
///   S = 1/(1 + L), T = L/(1 + L), and the input-disturbance-to-error map Pd/(1 + L).
/// Real-time: no.
#include <string>

#include "smlc/kernel/pid.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::analysis {

/// Which response `loop_response` returns (the --response values of `smlc bode`).
enum class Response { kPlant, kController, kLoop, kSensitivity, kComplementary, kDisturbance };
/// Parses plant|controller|loop|sensitivity|complementary|disturbance; throws
/// std::invalid_argument naming the value otherwise.
[[nodiscard]] Response parse_response(const std::string& name);

/// C(z) as a discrete state space (dt = sample_time_s). With Gamma = 0 the integrator is left
/// out (no pole-zero cancellation at z = 1).
[[nodiscard]] StateSpace pid_controller_ss(const PidConfig& c, double sample_time_s);

/// The chosen response of the loop of controller c on the discrete plant (plant.dt() is the
/// controller sample time). sensor_delay_samples >= 0.
[[nodiscard]] StateSpace loop_system(const StateSpace& plant, const PidConfig& c,
                                     int sensor_delay_samples, Response which);

/// The same for any discrete controller C(z) (u = -C(z) y; controller.dt() == plant.dt()).
[[nodiscard]] StateSpace loop_system(const StateSpace& plant, const StateSpace& controller,
                                     int sensor_delay_samples, Response which);
/// True when every closed-loop pole is inside the unit circle.
[[nodiscard]] bool closed_loop_stable(const StateSpace& plant, const PidConfig& c,
                                      int sensor_delay_samples);

/// Margins of L (stability_margins of the LTI toolkit, up to 0.999 Nyquist).
[[nodiscard]] StabilityMargins loop_margins(const StateSpace& plant, const PidConfig& c,
                                            int sensor_delay_samples);

/// "gain margin 6.02 dB at 1234.5 Hz, phase margin 35.1 deg at 700.2 Hz, crossover 700.2 Hz"
[[nodiscard]] std::string describe_margins(const StabilityMargins& m);

}  // namespace smlc::analysis
