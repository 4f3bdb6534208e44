#pragma once
/// The phase of the learning period, from the integer sample count (DESIGN.md section 2).
///
/// Two exact-enough representations, never a floating-point accumulation:
///  - rational: when fs*T = P/Q with a small denominator Q (100 kHz x 1/60 s = 5000/3), the
///    residue r_k = (k*Q) mod P is kept as an integer; the phase is r_k/P, exact forever, and
///    the sample phases repeat after P samples (Q periods);
///  - fixed point: otherwise (or after a run-time period change), a 64-bit accumulator in units
///    of 2^-64 period. The increment round(2^64 dt/T) is off by at most 2^-65 period per sample,
///    so the phase drifts by at most n * 2^-65 periods after n samples (2.7e-11 period after 1e9
///    samples).
/// Real-time: advance() and phase queries are noexcept, O(1), allocation-free.
#include <cmath>
#include <cstdint>
#include <limits>

namespace smlc {

/// Rational approximation of a positive ratio: value ~ num/den with den <= max_den.
struct Rational {
  std::int64_t num = 0;
  std::int64_t den = 1;
};

/// Finds P/Q with Q <= max_den and |P/Q - value| <= rel_tol*value; returns {0, 0} when none.
/// Used at setup only. Real-time: no (but noexcept and allocation-free).
inline Rational find_small_rational(double value, std::int64_t max_den = 1000,
                                    double rel_tol = 1e-9) noexcept {
  if (!(value > 0) || !std::isfinite(value)) return {0, 0};
  for (std::int64_t q = 1; q <= max_den; ++q) {
    const double p = std::round(value * static_cast<double>(q));
    if (p >= 1 && p < 9.0e15 && std::abs(p / static_cast<double>(q) - value) <= rel_tol * value) {
      return {static_cast<std::int64_t>(p), q};
    }
  }
  return {0, 0};
}

class PhaseClock {
 public:
  PhaseClock() = default;

  /// Sets up for sample time dt and period T. Real-time: no (setup).
  /// Returns false when dt or T is not positive and finite (the clock is then left unchanged).
  bool init(double sample_time_s, double period_s, std::int64_t max_den = 1000) noexcept {
    if (!(sample_time_s > 0) || !(period_s > 0) || !std::isfinite(sample_time_s) ||
        !std::isfinite(period_s)) {
      return false;
    }
    const Rational r = find_small_rational(period_s / sample_time_s, max_den);
    if (r.den != 0) {
      rational_ = true;
      p_ = static_cast<std::uint64_t>(r.num);
      q_ = static_cast<std::uint64_t>(r.den);
      residue_ = 0;
      inv_p_ = 1.0 / static_cast<double>(p_);
    } else {
      set_fixed_point(sample_time_s, period_s, 0);
    }
    return true;
  }

  /// Run-time period change (spindle speed): keeps the current phase, continues in fixed point.
  /// Real-time: yes (noexcept, O(1)).
  bool change_period(double sample_time_s, double period_s) noexcept {
    if (!(sample_time_s > 0) || !(period_s > 0) || !std::isfinite(sample_time_s) ||
        !std::isfinite(period_s)) {
      return false;
    }
    set_fixed_point(sample_time_s, period_s, fraction_fixed());
    return true;
  }

  /// Moves to the next sample. Real-time: yes.
  void advance() noexcept {
    if (rational_) {
      residue_ += q_;
      if (residue_ >= p_) residue_ -= p_;
    } else {
      acc_ += inc_;  // wraps modulo 2^64 = one period
    }
  }

  /// Phase in [0, 1) of the current sample.
  [[nodiscard]] double fraction() const noexcept {
    if (rational_) return static_cast<double>(residue_) * inv_p_;
    return static_cast<double>(acc_ >> 11) * 0x1.0p-53;
  }

  /// Phase `samples_back` samples earlier (for the phase-lead option).
  [[nodiscard]] double fraction_before(std::uint64_t samples_back) const noexcept {
    if (rational_) {
      const std::uint64_t back = (samples_back % p_) * q_ % p_;
      const std::uint64_t r = residue_ >= back ? residue_ - back : residue_ + p_ - back;
      return static_cast<double>(r) * inv_p_;
    }
    const std::uint64_t a = acc_ - inc_ * samples_back;
    return static_cast<double>(a >> 11) * 0x1.0p-53;
  }

  [[nodiscard]] bool is_rational() const noexcept { return rational_; }
  /// Distinct sample phases (P) when rational, 0 otherwise.
  [[nodiscard]] std::uint64_t phases_per_window() const noexcept { return rational_ ? p_ : 0; }
  /// Periods after which the phases repeat (Q) when rational, 0 otherwise.
  [[nodiscard]] std::uint64_t periods_per_window() const noexcept { return rational_ ? q_ : 0; }
  /// Integer phase index in [0, P) when rational (the table row).
  [[nodiscard]] std::uint64_t residue() const noexcept { return residue_; }
  [[nodiscard]] std::uint64_t residue_before(std::uint64_t samples_back) const noexcept {
    return residue_back(residue_offset(samples_back));
  }
  /// The residue offset of `samples_back` samples, in [0, P) (for residue_back; setup: it
  /// divides). 0 when not rational.
  [[nodiscard]] std::uint64_t residue_offset(std::uint64_t samples_back) const noexcept {
    return rational_ ? (samples_back % p_) * q_ % p_ : 0;
  }
  /// The residue `offset` (from residue_offset) earlier: no division. Real-time: yes.
  [[nodiscard]] std::uint64_t residue_back(std::uint64_t offset) const noexcept {
    return residue_ >= offset ? residue_ - offset : residue_ + p_ - offset;
  }

  /// Raw state, for saving and restoring the learned state.
  struct Raw {
    bool rational;
    std::uint64_t p, q, residue, acc, inc;
  };
  [[nodiscard]] Raw raw() const noexcept { return {rational_, p_, q_, residue_, acc_, inc_}; }
  void set_raw(const Raw& r) noexcept {
    rational_ = r.rational;
    p_ = r.p;
    q_ = r.q;
    residue_ = r.residue;
    acc_ = r.acc;
    inc_ = r.inc;
    inv_p_ = p_ ? 1.0 / static_cast<double>(p_) : 0.0;
  }
  void reset() noexcept {
    residue_ = 0;
    acc_ = 0;
  }

 private:
  [[nodiscard]] std::uint64_t fraction_fixed() const noexcept {
    if (!rational_) return acc_;
    // residue/P as a 64-bit fraction, exact to the last bit that matters.
    const long double f = static_cast<long double>(residue_) / static_cast<long double>(p_);
    return static_cast<std::uint64_t>(f * 0x1.0p64L);
  }
  void set_fixed_point(double dt, double period, std::uint64_t start) noexcept {
    const long double ratio = static_cast<long double>(dt) / static_cast<long double>(period);
    const long double frac = ratio - std::floor(ratio);
    // x86-64 long double has a 64-bit mantissa: the increment is exact to 2^-65 period.
    const long double scaled = frac * 0x1.0p64L + 0.5L;
    inc_ = scaled < 0x1.0p64L ? static_cast<std::uint64_t>(scaled) : 0;
    rational_ = false;
    acc_ = start;
    residue_ = 0;
  }

  bool rational_ = true;
  std::uint64_t p_ = 1, q_ = 1, residue_ = 0;
  std::uint64_t acc_ = 0, inc_ = 0;
  double inv_p_ = 1.0;
};

}  // namespace smlc
