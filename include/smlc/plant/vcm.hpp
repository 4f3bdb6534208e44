#pragma once
/// The paper's plant: the VCM of Eq. (22) with Table 1's values, and its rigid-body nominal model.
///   P(s) = k (1/s^2 + sum_{i=1,2} gamma_i / (s^2 + 2 zeta_i omega_i s + omega_i^2)) e^{-Td s}
/// Input: current u in A. Output: head position q in um. Real-time: no (setup).
/// State order of the continuous realisation (delay-free part, 6 states):
///   x0 = q_rigid (um), x1 = dq_rigid/dt (um/s), then for each mode i: x = modal position (um),
///   x' = modal velocity (um/s); the delay (Pade states, or stored past inputs) comes first in
///   the input path.
#include <string>

#include "smlc/lti/lti.hpp"

namespace smlc {

struct VcmParameters {
  double gain = 1.3e8;     ///< k (Table 1's K), um/(A s^2)
  double f1_hz = 5200.0;   ///< first resonance, Hz
  double f2_hz = 6100.0;   ///< second resonance, Hz
  double zeta1 = 0.02;     ///< first damping factor
  double zeta2 = 0.01;     ///< second damping factor
  double gamma1 = -1.2;    ///< residue of the first mode
  double gamma2 = -0.2;    ///< residue of the second mode
  double delay_s = 88e-6;  ///< Td, including the ZOH effect of Table 1's 11 kHz system
  /// Table 1's Td with the 11 kHz ZOH half-sample (45.45 us) removed: the transport part alone.
  static constexpr double kTransportDelayS = 88e-6 - 0.5 / 11000.0;
};

enum class DelayModel {
  kPade,   ///< Pade approximant (order 3 by default: the paper's choice)
  kExact,  ///< exact discrete delay (whole samples + fractional ZOH split); discrete only
  kNone,   ///< no delay
};
/// Throws std::invalid_argument naming the field, its value and the rule (k nonzero, f > 0 Hz,
/// zeta >= 0, delay >= 0 s, all finite).
void validate(const VcmParameters& p);
[[nodiscard]] DelayModel parse_delay_model(const std::string& name);  // "pade"|"exact"|"none"
[[nodiscard]] std::string to_string(DelayModel m);

/// The delay-free VCM (6 states), continuous.
[[nodiscard]] StateSpace vcm_delay_free(const VcmParameters& p = {});
/// Continuous VCM with a Pade delay (kPade) or none (kNone); kExact throws (continuous).
[[nodiscard]] StateSpace vcm_continuous(const VcmParameters& p = {},
                                        DelayModel delay = DelayModel::kPade, int pade_order = 3);
/// Discrete VCM at sample rate fs: ZOH of the continuous model (Pade/none), or the exact delay.
[[nodiscard]] StateSpace vcm_discrete(double sample_rate_hz, const VcmParameters& p = {},
                                      DelayModel delay = DelayModel::kPade, int pade_order = 3);
/// Rigid-body nominal model k/s^2 (2 states: position um, velocity um/s), continuous.
[[nodiscard]] StateSpace vcm_rigid_body(const VcmParameters& p = {});
/// The exact frequency response of Eq. (22) (true e^{-j w Td}), for checks.
[[nodiscard]] ComplexVector vcm_frequency_response_exact(const VcmParameters& p,
                                                         const Vector& freq_hz);

}  // namespace smlc
