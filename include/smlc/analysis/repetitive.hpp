#pragma once
/// The plug-in repetitive controller's analysis (kernel/repetitive.hpp, issue 14): its stability
/// condition and its predicted convergence, from the loop it is plugged into.
///
/// With the learned w entering where the error does (u = -C (e + w)), the map from w to e is
/// minus the loop's complementary sensitivity T(z) = P C / (1 + P C); T is what is given (any
/// discrete SISO system whose negative is the map from w to e). For an exact period N dt and no
/// noise, the periodic part of e at frequency f evolves from period to period by
///   lambda(f) = Q(e^jw) (1 - k_r e^{jwk} T(e^jw)),  w = 2 pi f dt,
/// exactly at the harmonics f = h/(N dt) once the feedback loop's own transient has died out.
/// Stability (sufficient, Tomizuka et al.): |lambda| < 1 at every frequency 0..Nyquist where
/// the RC acts (frequencies with k_r |T| < 1e-9, e.g. 0 Hz under an integrating baseline, leave
/// lambda = Q, |Q| <= 1: not counted). Inside
/// the Q-filter's band (0..f_c; 0..Nyquist for Q = 1) this is |1 - k_r z^k T| < 1 (|Q| ~ 1), the
/// condition the tuning controls; above it Q's attenuation makes |lambda| < 1 at the price of
/// not learning there. Units: Hz, s. Real-time: no.
#include <cstdint>
#include <string>
#include <vector>

#include "smlc/kernel/repetitive.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc::analysis {

struct RepetitiveCheck {
  bool stable = false;           ///< max |lambda| over the grid 0..Nyquist < 1
  double worst_factor = 0;       ///< max |lambda(f)| over the grid
  double worst_hz = 0;           ///< where
  double band_hz = 0;            ///< the Q-filter's band edge f_c (Nyquist for Q = 1)
  double band_worst_factor = 0;  ///< max |1 - k_r e^{jwk} T| over 0..band_hz
  double band_worst_hz = 0;
  std::int64_t period_samples = 0;      ///< N = round(T/dt)
  double period_error_s = 0;            ///< T - N dt (the rounding of a fractional period)
  std::vector<double> harmonic_hz;      ///< h/(N dt), h = 0 .. harmonics
  std::vector<double> harmonic_factor;  ///< |lambda| there: the predicted rate per period
  std::string message;                  ///< the verdict, with numbers, for a terminal
};

/// Checks the RC of `config` at rate fs on the loop's T (`t_map`: w -> e is -T; discrete SISO)
/// on `grid` points from 0 to Nyquist, and predicts the rates at harmonics 0..`harmonics` of
/// 1/(N dt). Throws std::invalid_argument for a configuration the kernel refuses or a map that
/// is not discrete SISO at 1/fs.
[[nodiscard]] RepetitiveCheck check_repetitive(const RepetitiveConfig& config, double fs,
                                               const StateSpace& t_map, int harmonics,
                                               int grid = 4000);

/// The rc* controllers' tuning rule (docs/controllers.md): the configuration whose slowest
/// learned frequency decays closest to `target` per period, stable with a margin.
///   lambda(f) = Q(e^jw) (1 - k_r e^{jwk} T(e^jw)) on 1000 points 0..Nyquist and at `learn_hz`;
///   Q candidates, in order (the first with an admissible configuration wins): Q = 1 (m = 0),
///   then m = 16 with f_c = 0.25, 0.15, 0.1, 0.05, 0.025, 0.0125 x fs, each above 1.5 x the
///   highest learned frequency; for each, every lead k = 0 .. min(64, N - m - 1) and
///   k_r = g / |T(f_1)| (f_1 the lowest nonzero learned frequency, or the lowest one) for 61
///   values of g from 0.01 to 10 (log-spaced). Admissible: at every grid frequency
///   |lambda| <= 1 - 0.01 min(1, k_r |Q T|) (the contraction keeps 1 % of the learning's own
///   term: a margin; where the loop blocks w, T ~ 0, |lambda| = |Q| <= 1) and
///   check_repetitive's 4000-point scan stable. Chosen: the
///   smallest |ln r - ln target|, r = max |lambda(learn_hz)|; ties within 1e-3: smaller
///   max |lambda|. `tune_q`, `tune_lead`, `tune_kr` false keep base's m and f_c, k, k_r.
struct RepetitiveTuning {
  bool found = false;
  RepetitiveConfig config;    ///< base with the tuned fields
  double slowest_factor = 0;  ///< r: max |lambda| at learn_hz
  double worst_factor = 0;    ///< max |lambda| over the grid
  std::string message;        ///< what was chosen (or why nothing was), with numbers
};
[[nodiscard]] RepetitiveTuning tune_repetitive(const RepetitiveConfig& base, bool tune_q,
                                               bool tune_lead, bool tune_kr, double fs,
                                               const StateSpace& t_map,
                                               const std::vector<double>& learn_hz, double target);

/// Q(e^jw) of the RC's filter at f (Hz): real (zero phase).
[[nodiscard]] double repetitive_q_response(const RepetitiveConfig& config, double fs, double f_hz);

/// Periods for a component shrinking by `factor` per period to fall by `ratio` (< 1):
/// ceil(log ratio / log factor); -1 when factor >= 1 (never), 0 when factor == 0 (one period).
[[nodiscard]] int periods_to(double factor, double ratio);

}  // namespace smlc::analysis
