#pragma once
/// Library-side validation of the peers' blocks (issue 14): the plug-in repetitive controller
/// (kernel/repetitive.hpp) and adaptive feedforward cancellation (kernel/afc.hpp). As
/// validate.hpp: every problem at once, the dotted key, the value at full precision and the
/// rule with its unit; everything the kernel's init() refuses is reported here first.
/// Real-time: no.
#include <string>
#include <vector>

#include "smlc/control/problem.hpp"
#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/repetitive.hpp"

namespace smlc {

/// Every problem of an RC configuration at sample time dt (s). Keys: period_s, kr,
/// lead_samples, q_half_order, q_cutoff_hz, max_samples. Rules: T finite > 0; k_r finite >= 0;
/// lead k >= 0; 0 <= m <= kMaxQFilterHalfOrder; with m > 0, 0 < f_c < 1/(2 dt); N = round(T/dt)
/// >= m + k + 1 (the filter's and the lead's reach stay inside the last period) and N <=
/// max_samples.
[[nodiscard]] std::vector<Problem> find_problems(const RepetitiveConfig& config,
                                                 double sample_time_s,
                                                 const std::string& key_prefix = "");

/// Every problem of an AFC configuration at sample time dt (s). Keys: period_s, harmonics
/// (the count), harmonics[i].order, .mu, .phase_rad. Rules: T finite > 0; 1..kMaxAfcHarmonics
/// harmonics; orders >= 0, distinct, below the Nyquist frequency (n / T < 1 / (2 dt)); mu finite
/// >= 0; phase finite.
[[nodiscard]] std::vector<Problem> find_problems(const AfcConfig& config, double sample_time_s,
                                                 const std::string& key_prefix = "");

}  // namespace smlc
