#pragma once
// The test rig of the fault cases: the paper's VCM at 100 kHz with the PD and the SMLC side by
// side, each in its own copy of the simulator's closed loop (sim/closed_loop.hpp), fed by the
// same disturbance and measurement samples; per-period statistics of the true error.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "smlc/disturbance/disturbance.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/lti/lti.hpp"
#include "smlc/plant/vcm.hpp"
#include "smlc/sim/closed_loop.hpp"

namespace smlc::faults::detail {

inline constexpr double kFs = 100e3;       // controller rate, Hz
inline constexpr double kDt = 1.0 / kFs;   // s
inline constexpr double kF0 = 60.0;        // disturbance fundamental of Eq. (23), Hz
inline constexpr double kT = 1.0 / kF0;    // its period, s
inline constexpr double kK = 3.383e-5;     // A/(um/s): crossover ~755 Hz, PM ~46 deg
inline constexpr double kLambda = 1466.0;  // 1/s
inline constexpr double kKL = 0.1;         // A/um: K_L h / K = 1.97 with N = 25
inline constexpr int kN = 25;              // basis content N f0 / 2 = 750 Hz < phase limit
inline constexpr double kSpOverH = 1.5;    // kernel span sp = 1.5 h
inline constexpr double kScale = 0.01;     // Eq. (23): 0.01 A

using Plant = sim::LtiPlant<16>;
using Pd = PidController<double>;
using Smlc = SlidingModeLearningController<double, 1>;

/// The paper's VCM (Table 1, T_d = 88 us, Pade(3)) at 100 kHz, optionally varied.
[[nodiscard]] StateSpace vcm_plant(double resonance_factor = 1.0, double gain_factor = 1.0);
/// A description of the plant for the learned-state fingerprint.
[[nodiscard]] std::string plant_description(double resonance_factor = 1.0,
                                            double gain_factor = 1.0);

[[nodiscard]] PidConfig pd_config(double limit_a = 0.0);
[[nodiscard]] SmlcConfig smlc_config(int n = kN, double period_s = kT, double limit_a = 0.0);
/// d1 of Eq. (23) at f0 (A).
[[nodiscard]] SignalSpec d1(double f0_hz = kF0);
/// Peak |d1| over a period (A), from the waveform on a fine grid.
[[nodiscard]] double d1_peak_a();

/// Per-period statistics of one controller (period j = ticks ceil(j fs T) .. ceil((j+1) fs T)-1).
struct PeriodStats {
  std::vector<double> rms_um, peak_um, w_peak_a;
  double sum2 = 0, peak = 0, wpeak = 0;
  std::int64_t count = 0;
  void add(double e, double w) {
    sum2 += e * e;
    peak = std::max(peak, std::abs(e));
    wpeak = std::max(wpeak, std::abs(w));
    ++count;
  }
  void close() {
    rms_um.push_back(count > 0 ? std::sqrt(sum2 / static_cast<double>(count)) : 0.0);
    peak_um.push_back(peak);
    w_peak_a.push_back(wpeak);
    sum2 = peak = wpeak = 0;
    count = 0;
  }
};

/// The PD and the SMLC on the same plant, disturbance and measurement.
class Bench {
 public:
  Bench(const StateSpace& plant, const SignalSpec& disturbance, const PidConfig& pd,
        const SmlcConfig& smlc, const SignalSpec& measurement = {}, std::uint64_t seed = 1);

  sim::ClosedLoop<Plant, Pd> pd;
  sim::ClosedLoop<Plant, Smlc> smlc;
  SignalGenerator disturbance;
  SignalGenerator measurement;
  PeriodStats pd_stats, smlc_stats;
  std::int64_t k = 0;          // next tick
  std::int64_t nan_until = 0;  // measurement NaN for ticks < nan_until
  double glitch_um = 0.0;      // added to the next tick's measurement only
  std::int64_t pd_nonfinite = 0, smlc_nonfinite = 0, pd_saturated = 0, smlc_saturated = 0;
  /// Called after each tick with the tick and both loops' values (optional).
  std::function<void(std::int64_t, const sim::TickValues&, const sim::TickValues&)> observe;

  /// Runs n ticks.
  void run(std::int64_t n);
  /// Runs to the start of metric period j (0-based).
  void run_to_period(std::int64_t j);
  /// Index of the period tick k belongs to.
  [[nodiscard]] std::int64_t period_of(std::int64_t tick) const;
  [[nodiscard]] std::int64_t period_start(std::int64_t j) const;

 private:
  std::int64_t period_j_ = 0, next_boundary_ = 0;
};

/// Mean of v[from, to).
[[nodiscard]] double mean(const std::vector<double>& v, std::size_t from, std::size_t to);
/// Max of v[from, to).
[[nodiscard]] double max_of(const std::vector<double>& v, std::size_t from, std::size_t to);
/// First index i >= from from which v[i..to) stays <= level; -1 if never.
[[nodiscard]] std::int64_t settles_from(const std::vector<double>& v, std::size_t from,
                                        double level, std::size_t to = SIZE_MAX);
/// A number for tables: 3 significant digits (shortest round-trip for integers).
[[nodiscard]] std::string fmt(double v, int digits = 3);

/// A copy of the SMLC's learned state in another controller with the same basis (used to lift
/// an actuator limit at run time: the kernel takes its limit at init()).
void transfer_state(const Smlc& from, Smlc& to);

}  // namespace smlc::faults::detail
