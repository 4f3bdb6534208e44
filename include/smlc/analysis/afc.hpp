#pragma once
/// Adaptive feedforward cancellation's analysis and tuning (kernel/afc.hpp, issue 14).
///
/// The AFC law is the LTI filter w = -sum_h mu_h H_h(z) e, H_h(z) = sum_{n>=1} cos(omega_h n -
/// phi_h) z^-n (omega_h in rad/sample), realised with two states per harmonic (a rotation by
/// omega_h; one state for the bias). Closed with the loop's map G from w to e, the harmonic h's
/// error decays with the closed-loop pole nearest e^{j omega_h}: per period (fs T samples) by
/// |p_h|^(fs T). This is exact for the linear loop (no averaging approximation).
/// Tuning rule (tune_afc): phi_h = arg G(e^{j omega_h}), mu_h from the averaged rate
/// 1 - mu_h |G_h| / 2 per sample (1 - mu_0 |G_0| for the bias) set to a target factor per
/// period. Units: Hz, s. Real-time: no.
#include <vector>

#include "smlc/kernel/afc.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::analysis {

struct AfcPrediction {
  std::vector<double> harmonic_hz;        ///< n_h / T
  std::vector<double> factor_per_period;  ///< |p_h|^(fs T), the predicted rate of harmonic h
  double spectral_radius = 0;             ///< of the whole closed loop (per sample)
  bool stable = false;                    ///< every closed-loop pole inside the unit circle
};

/// The exact per-harmonic rates of `config` at fs on the loop map w -> e (`g_map`, discrete SISO
/// at 1/fs). Throws std::invalid_argument for a configuration the kernel refuses.
[[nodiscard]] AfcPrediction predict_afc(const AfcConfig& config, double fs,
                                        const StateSpace& g_map);

/// phi_h and mu_h for `orders` (harmonics n/T) by the rule above for a target factor per period.
[[nodiscard]] AfcConfig tune_afc(const std::vector<int>& orders, double period_s, double fs,
                                 const StateSpace& g_map, double target_factor_per_period);

}  // namespace smlc::analysis
