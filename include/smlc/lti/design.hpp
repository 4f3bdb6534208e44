#pragma once
/// Designers of feedback blocks (continuous prototypes, python-control / MATLAB conventions),
/// and their discretisation by the toolkit's c2d. Frequencies in Hz, omega = 2 pi f in rad/s.
/// Every designer validates its arguments and throws std::invalid_argument naming the argument,
/// its value and the rule. The kernel runs the discretised blocks (smlc/kernel/lti_controller.hpp).
/// Real-time: no (setup code).
#include <cmath>
#include <string>

#include "smlc/lti/lti.hpp"

namespace smlc::design {

/// PID with a filtered derivative: C(s) = kp + ki/s + kd s/(tf_s s + 1) (the parallel form;
/// tf_s = 0 only with kd = 0: an ideal derivative is improper). ki = 0 gives the PD (no pole at
/// s = 0). Gains any sign, finite; tf_s >= 0.
[[nodiscard]] TransferFunction pid(double kp, double ki, double kd, double tf_s);

/// Second-order notch: N(s) = (s^2 + 2 zeta_num w s + w^2)/(s^2 + 2 zeta_den w s + w^2),
/// w = 2 pi frequency_hz: unit gain far from w, |N(jw)| = zeta_num/zeta_den at w (zeta_num = 0:
/// a zero of transmission). frequency_hz > 0, zeta_num >= 0, zeta_den > 0.
[[nodiscard]] TransferFunction notch(double frequency_hz, double zeta_num, double zeta_den);

/// Peak (resonant) filter: the notch with zeta_num = gain zeta, zeta_den = zeta: unit gain far
/// from w and `gain` at w. frequency_hz > 0, zeta > 0, gain > 0.
[[nodiscard]] TransferFunction peak(double frequency_hz, double zeta, double gain);

/// Lead-lag: C(s) = gain (s/wz + 1)/(s/wp + 1), wz = 2 pi zero_hz, wp = 2 pi pole_hz (lead when
/// zero_hz < pole_hz). zero_hz > 0, pole_hz > 0, gain finite.
[[nodiscard]] TransferFunction lead_lag(double zero_hz, double pole_hz, double gain = 1.0);

/// Low-pass of order 1, w/(s + w), or 2, w^2/(s^2 + 2 zeta w s + w^2); w = 2 pi cutoff_hz.
/// cutoff_hz > 0, order 1 or 2, zeta > 0 (order 2).
[[nodiscard]] TransferFunction lowpass(double cutoff_hz, int order = 1, double zeta = M_SQRT1_2);

/// A continuous design discretised: c2d(sys, sample_time_s, method, prewarp_hz) with the
/// checks a feedback block needs: sys continuous and proper. Returns the discrete transfer
/// function.
[[nodiscard]] TransferFunction discretize(const TransferFunction& sys, double sample_time_s,
                                          C2dMethod method, double prewarp_hz = 0.0);

}  // namespace smlc::design
