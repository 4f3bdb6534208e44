#pragma once
/// The plug-in repetitive controller (RC) of Tomizuka, Tsao and Chew (internal-model principle,
/// a one-period memory; Chew & Tomizuka 1990 for the disk drive), as a real-time kernel block,
/// and the plug-in that adds it to any LTI baseline loop (issue 14).
///
/// Law (discrete time, sample k, period N samples):
///   v[i] = w[i] + k_r e[i + k]                       (k = lead_samples, the phase lead)
///   w[k] = sum_{j=-m..m} q_j v[k - N + j]            (Q(z) = sum q_j z^j, zero phase)
/// i.e. W(z) = Q(z) z^-N (W(z) + k_r z^k E(z)). The plug-in feeds the baseline controller C with
/// e + w (RepetitivePlugin: u = -C(e + w), the learned signal enters where the error does), so the
/// map from w to e is minus the loop's complementary sensitivity T = PC/(1 + PC) and, per period,
///   E_{j+1}(e^jw) = Q(e^jw) (1 - k_r e^{jwk} T(e^jw)) E_j(e^jw)       (exact period, no noise)
/// for the periodic part; the RC is stable when |Q (1 - k_r z^k T)| < 1 on the unit circle
/// (analysis::check_repetitive, smlc/analysis/repetitive.hpp, checks it and predicts the rates).
///
/// Period: N = round(T / dt) samples (nearest, halves away from zero, std::llround): a fractional
/// period T/dt is rounded, and the difference T - N dt is a period mismatch the learning does not
/// follow (the compare report measures its cost).
/// Q-filter: order 2m + 1 taps of a Hamming-windowed sinc low-pass of cutoff f_c, scaled to a DC
/// gain of 1 (m = 0: Q = 1, the pure internal model). Its non-causal half reaches m samples into
/// the last period, so N >= m + k + 1.
/// Memory: N + m + 1 values of v (one period plus the filter's reach), Scalar each.
/// Non-finite e: w is output as learned, nothing of e is learned (the sample counts as e = 0),
/// the status says kNonFiniteInput (per lane for Lanes).
/// init() allocates; step() is noexcept, allocation-free, O(m) and constant time.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc {

/// Largest half-order m of the Q-filter (2m + 1 taps).
inline constexpr int kMaxQFilterHalfOrder = 64;

struct RepetitiveConfig {
  double period_s = 0;     ///< T, s: N = round(T/dt) samples of memory
  double kr = 0;           ///< learning gain k_r (dimensionless: w and e in um)
  int lead_samples = 0;    ///< k: the phase lead (z^k), samples
  int q_half_order = 0;    ///< m: 2m + 1 taps (0 = Q = 1)
  double q_cutoff_hz = 0;  ///< f_c of the low-pass (used when m > 0), 0 < f_c < fs/2
  std::int64_t max_samples = std::int64_t{1} << 24;  ///< cap on N (setup memory)
};

/// N = round(T/dt). Real-time: yes.
inline std::int64_t repetitive_period_samples(double period_s, double sample_time_s) noexcept {
  return std::llround(period_s / sample_time_s);
}

/// The Q-filter's taps q_{-m..m} (2m + 1 values, q[m] the centre) into `taps`. Returns false
/// when taps.size() != 2m + 1. Real-time: yes (no allocation).
inline bool repetitive_q_taps(const RepetitiveConfig& c, double sample_time_s,
                              std::span<double> taps) noexcept {
  const int m = c.q_half_order;
  if (taps.size() != static_cast<std::size_t>(2 * m + 1)) return false;
  if (m == 0) {
    taps[0] = 1.0;
    return true;
  }
  const double wc = 2.0 * std::numbers::pi * c.q_cutoff_hz * sample_time_s;  // rad/sample
  double sum = 0;
  for (int j = -m; j <= m; ++j) {
    const double sinc = j == 0 ? wc / std::numbers::pi : std::sin(wc * j) / (std::numbers::pi * j);
    const double hamming = 0.54 + 0.46 * std::cos(std::numbers::pi * j / (m + 1));
    taps[static_cast<std::size_t>(j + m)] = sinc * hamming;
    sum += sinc * hamming;
  }
  for (double& t : taps) t /= sum;
  return true;
}

/// Checks a configuration (see the header comment). Real-time: no. Never throws.
inline InitStatus check_config(const RepetitiveConfig& c, double sample_time_s) noexcept {
  if (!(sample_time_s > 0) || !std::isfinite(sample_time_s)) return InitStatus::kBadSampleTime;
  if (!std::isfinite(c.kr) || c.kr < 0) return InitStatus::kBadGain;
  if (!(c.period_s > 0) || !std::isfinite(c.period_s)) return InitStatus::kBadPeriod;
  if (c.q_half_order < 0 || c.q_half_order > kMaxQFilterHalfOrder || c.lead_samples < 0) {
    return InitStatus::kBadOption;
  }
  if (c.q_half_order > 0 && !(c.q_cutoff_hz > 0 && c.q_cutoff_hz < 0.5 / sample_time_s)) {
    return InitStatus::kBadOption;
  }
  const double n = std::round(c.period_s / sample_time_s);
  if (!(n >= c.q_half_order + c.lead_samples + 1.0) || !(n <= static_cast<double>(c.max_samples))) {
    return InitStatus::kBadPeriod;
  }
  return InitStatus::kOk;
}

template <typename Scalar = double>
class RepetitiveController {
 public:
  /// Sets up (allocates the memory and the taps). On failure the controller is unchanged.
  /// Real-time: no.
  InitStatus init(const RepetitiveConfig& config, double sample_time_s) noexcept {
    const InitStatus st = check_config(config, sample_time_s);
    if (st != InitStatus::kOk) return st;
    cfg_ = config;
    dt_ = sample_time_s;
    n_ = repetitive_period_samples(config.period_s, sample_time_s);
    m_ = config.q_half_order;
    lead_ = config.lead_samples;
    len_ = n_ + m_ + 1;
    taps_.assign(static_cast<std::size_t>(2 * m_ + 1), 0.0);
    (void)repetitive_q_taps(config, sample_time_s, taps_);
    v_.assign(static_cast<std::size_t>(len_), Scalar(0));
    kr_ = Scalar(config.kr);
    reset();
    return InitStatus::kOk;
  }

  /// One sample: e in um; returns w (the learned correction, um) in .u and .w, e in .s.
  /// Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const Mask finite = lanes::is_finite(error_um);
    // w[k] = sum_j q_j v[k - N + j]: indices k-N-m .. k-N+m, all complete (N >= m + k + 1).
    Scalar w(0);
    std::int64_t slot = wrap(k_ - n_ - m_);
    for (int j = 0; j <= 2 * m_; ++j) {
      w = w + Scalar(taps_[static_cast<std::size_t>(j)]) * v_[static_cast<std::size_t>(slot)];
      slot = slot + 1 == len_ ? 0 : slot + 1;
    }
    v_[static_cast<std::size_t>(wrap(k_))] = w;
    // v[k - lead] += k_r e[k] (before the start nothing is learned: that memory is 0).
    if (k_ >= lead_) {
      const Scalar e = lanes::select(finite, error_um, Scalar(0));
      Scalar& v = v_[static_cast<std::size_t>(wrap(k_ - lead_))];
      v = v + kr_ * e;
    }
    ++k_;
    return {w, error_um, w, lanes::make_status(finite, Mask(false))};
  }

  /// Zeroes the memory and the sample count.
  void reset() noexcept {
    for (Scalar& v : v_) v = Scalar(0);
    k_ = 0;
  }

  // --- learned state, for saving and restoring: the memory and the sample count are all of it
  [[nodiscard]] std::span<const Scalar> memory() const noexcept { return v_; }
  [[nodiscard]] std::span<Scalar> memory() noexcept { return v_; }
  [[nodiscard]] std::int64_t sample_count() const noexcept { return k_; }
  void set_sample_count(std::int64_t k) noexcept { k_ = k < 0 ? 0 : k; }

  [[nodiscard]] std::int64_t period_samples() const noexcept { return n_; }
  [[nodiscard]] std::span<const double> taps() const noexcept { return taps_; }
  [[nodiscard]] const RepetitiveConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] double sample_time_s() const noexcept { return dt_; }
  /// Bytes of learned state (the memory).
  [[nodiscard]] std::size_t memory_bytes() const noexcept { return v_.size() * sizeof(Scalar); }

 private:
  using Mask = lanes::mask_t<Scalar>;
  [[nodiscard]] std::int64_t wrap(std::int64_t i) const noexcept {
    std::int64_t r = i % len_;
    return r < 0 ? r + len_ : r;
  }

  RepetitiveConfig cfg_{};
  double dt_ = 1.0;
  std::int64_t n_ = 1, len_ = 2, k_ = 0;
  int m_ = 0, lead_ = 0;
  Scalar kr_{};
  std::vector<double> taps_;
  std::vector<Scalar> v_;  // v[i] at slot i mod (N + m + 1)
};

/// The RC plugged into an LTI baseline loop: u = -C(z) (e + w) (the chain of LtiController,
/// block 0 = C then its filters), w = the RC's output for the error e. Real-time: step() and
/// step_substep() are noexcept and allocation-free.
template <typename Scalar = double, int MaxBlocks = 8, int MaxStates = 16>
class RepetitivePlugin {
 public:
  using Baseline = LtiController<Scalar, MaxBlocks, MaxStates>;
  using Block = typename Baseline::Block;

  /// Real-time: no.
  InitStatus init(const RepetitiveConfig& config, double sample_time_s,
                  std::span<const Block> blocks, int substeps) noexcept {
    Baseline b;
    InitStatus st = b.init(blocks, substeps);
    if (st != InitStatus::kOk) return st;
    RepetitiveController<Scalar> rc;
    st = rc.init(config, sample_time_s);
    if (st != InitStatus::kOk) return st;
    baseline_ = b;
    rc_ = std::move(rc);
    return InitStatus::kOk;
  }

  /// Substep 0: e in um, u out in A; w the RC's output (um), s = e. Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const StepResult<Scalar> r = rc_.step(error_um);
    const StepResult<Scalar> b = baseline_.step(error_um + r.w);
    return {b.u, error_um, r.w, r.status};
  }
  /// Substep j of the same sample (the baseline's input held). Real-time: yes.
  [[nodiscard]] Scalar step_substep(int j) noexcept { return baseline_.step_substep(j); }

  void reset() noexcept {
    rc_.reset();
    baseline_.reset();
  }
  [[nodiscard]] int substeps() const noexcept { return baseline_.substeps(); }
  [[nodiscard]] RepetitiveController<Scalar>& learner() noexcept { return rc_; }
  [[nodiscard]] const RepetitiveController<Scalar>& learner() const noexcept { return rc_; }
  [[nodiscard]] Baseline& baseline() noexcept { return baseline_; }
  [[nodiscard]] const Baseline& baseline() const noexcept { return baseline_; }

 private:
  RepetitiveController<Scalar> rc_{};
  Baseline baseline_{};
};

}  // namespace smlc
