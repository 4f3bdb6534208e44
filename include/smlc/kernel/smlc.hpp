#pragma once
/// The sliding-mode based learning controller (SMLC) of the paper, Section 2, as a real-time
/// kernel for an n-degree-of-freedom system with diagonal gains (n = 1: the VCM).
///
///   Eq. (8)       s = de/dt + Lambda e + Gamma integral(e)
///   Eq. (10)      u = w~ - K s - Q sgn(s)
///   Eq. (11)-(12) w~(t) = sum_i c_i z_i(t),  z_i(t) = integral Ker(t,tau) Phi_i(tau) dtau
///   Eq. (13)      dc_i/dt = -K_L z_i(t) s(t)          (our reading, DESIGN.md section 2)
///
/// Discrete time (DESIGN.md section 2): w~[k] from the coefficients before their update, then
/// c_i <- c_i - K_L dt z_i(t_k - lead dt) s[k]; the phase comes from the integer sample count
/// (PhaseClock). A step touches only the shape functions in the kernel window: its cost depends
/// on sp/h, not on N. With the Fourier basis (basis = kFourier, the paper's Section 4
/// alternative: z_i the cos/sin of harmonics 1..H and a constant, N = 2H + 1, basis.hpp) every
/// coefficient is learned every sample: the step costs O(N); the same law, table and options.
///
/// Options (all off by default, so that the default is the paper's law): boundary layer
/// sat(s/phi), phase lead, leakage, actuator limit (integral and learning frozen while
/// saturated), run-time period change with the coefficients carried over.
///
/// init() may allocate; step() never allocates, never throws, and runs in constant time.
/// The library's make_smlc() validates a configuration and throws with every problem named;
/// init() only returns a status code, so the kernel builds with -fno-exceptions.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "smlc/kernel/basis.hpp"
#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/phase_clock.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/sliding_surface.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc {

/// Gains and options of the SMLC. Units: e in um, u in A, t in s.
struct SmlcConfig {
  double K = 0.0;       ///< K in Eq. (10), A/(um/s)
  double Lambda = 0.0;  ///< Lambda in Eq. (8), 1/s
  double Gamma = 0.0;   ///< Gamma in Eq. (8), 1/s^2
  double Q = 0.0;       ///< Q in Eq. (10), A (switching gain)
  double KL = 0.0;      ///< K_L in Eq. (13), A/um (learning gain; 0 = no learning)
  int N = 0;            ///< number of independent shape functions on the period (Eq. 14)
  double period_s = 0;  ///< T, the learning period the controller assumes (key period_s)
  double sp_s = 0.0;    ///< kernel span sp of Fig. 4, s; 0 = Dirac kernel (z_i = Phi_i)
  KernelNormalization kernel_normalization = KernelNormalization::kUnitArea;
  int lead_samples = 0;         ///< phase lead of the update, samples (0 = the paper's law)
  double boundary_layer = 0.0;  ///< phi of sat(s/phi), um/s (0 = sgn(s), the paper's law)
  double leakage_per_s = 0.0;   ///< sigma: each coefficient decays at this mean rate, 1/s
  double u_limit_a = 0.0;       ///< actuator limit |u| <= u_limit_a, A (0 = none)
  bool allow_undersampled_basis = false;  ///< permit d = 2T/N < 2 dt (the paper's Sec. 4 case)
  std::int64_t max_table_entries = std::int64_t{1} << 22;  ///< z table size cap (setup memory)
  /// The shape functions: hats (default, the paper's law) or the Fourier series (basis.hpp:
  /// N = 2H + 1 coefficients, 1 then cos, sin of harmonics 1..H, every coefficient learned every
  /// sample). Key `basis`, `H` the number of harmonics.
  BasisKind basis = BasisKind::kHat;
};

/// The number of harmonics H of a Fourier-basis configuration (N = 2H + 1).
constexpr int fourier_harmonics(const SmlcConfig& c) noexcept { return (c.N - 1) / 2; }

/// Whether a period T keeps every harmonic of the basis representable at dt: for the hats the
/// support d = 2T/N spans two samples (h >= dt), for the Fourier basis H/T is below the Nyquist
/// frequency 1/(2 dt). The 1e-12 relative slack lets a T that is a whole number of samples pass.
inline bool basis_fits(const SmlcConfig& c, double period_s, double sample_time_s) noexcept {
  if (c.basis == BasisKind::kFourier) {
    return 2.0 * fourier_harmonics(c) * sample_time_s < period_s * (1.0 - 1e-12);
  }
  return period_s / c.N >= sample_time_s * (1.0 - 1e-12);
}

/// Checks a configuration for the kernel. Real-time: no. Never throws.
inline InitStatus check_config(const SmlcConfig& c, double sample_time_s) noexcept {
  auto bad = [](double v) { return !std::isfinite(v) || v < 0; };
  if (!(sample_time_s > 0) || !std::isfinite(sample_time_s)) return InitStatus::kBadSampleTime;
  if (bad(c.K) || bad(c.Lambda) || bad(c.Gamma) || bad(c.Q) || bad(c.KL)) {
    return InitStatus::kBadGain;
  }
  if (!(c.period_s > 0) || !std::isfinite(c.period_s)) return InitStatus::kBadPeriod;
  if (c.N < 2) return InitStatus::kBadBasis;
  if (c.basis != BasisKind::kHat && c.basis != BasisKind::kFourier) return InitStatus::kBadBasis;
  // Fourier: N = 2H + 1 (odd, H >= 1); leakage is defined for the hats' positive regressor.
  if (c.basis == BasisKind::kFourier && (c.N % 2 == 0 || c.leakage_per_s != 0)) {
    return c.N % 2 == 0 ? InitStatus::kBadBasis : InitStatus::kBadOption;
  }
  if (!c.allow_undersampled_basis && !basis_fits(c, c.period_s, sample_time_s)) {
    return InitStatus::kBadBasis;
  }
  if (!std::isfinite(c.sp_s) || c.sp_s < 0 || c.sp_s > c.period_s) return InitStatus::kBadSpan;
  if (c.sp_s == 0 && c.kernel_normalization == KernelNormalization::kPeakOne) {
    return InitStatus::kBadSpan;
  }
  if (c.lead_samples < 0 || bad(c.boundary_layer) || bad(c.leakage_per_s) || bad(c.u_limit_a)) {
    return InitStatus::kBadOption;
  }
  return InitStatus::kOk;
}

/// Output of one SMLC sample (single degree of freedom).
template <typename Scalar>
struct StepResult {
  Scalar u;                        ///< control current, A
  Scalar s;                        ///< sliding variable, um/s (held value on a non-finite input)
  Scalar w;                        ///< learned feedforward w~, A
  lanes::status_t<Scalar> status;  ///< kOk, kNonFiniteInput or kSaturated (per lane for Lanes)
};

template <typename Scalar = double, int Dof = 1>
class SlidingModeLearningController {
  static_assert(Dof >= 1, "at least one degree of freedom");

 public:
  using Vec = std::array<Scalar, Dof>;

  /// Sets up (allocates the coefficients and the z table). Real-time: no.
  /// Returns a status; on failure the controller is left unchanged.
  /// table_from (optional): a controller already on its z table for the same sample time and a
  /// configuration with the same table (same_table()); its table is copied instead of computed,
  /// with the same values (a batch of many lane groups computes it once). Otherwise, or when
  /// null, the table is computed.
  InitStatus init(const SmlcConfig& config, double sample_time_s,
                  const SlidingModeLearningController* table_from = nullptr) noexcept {
    const InitStatus st = check_config(config, sample_time_s);
    if (st != InitStatus::kOk) return st;
    PhaseClock clock;
    if (!clock.init(sample_time_s, config.period_s)) return InitStatus::kBadPeriod;
    cfg_ = config;
    dt_ = sample_time_s;
    clock_ = clock;
    n_ = config.N;
    const double h = config.period_s / config.N;
    sp_over_h_ = config.sp_s / h;
    fourier_ = config.basis == BasisKind::kFourier;
    active_ = fourier_ ? n_ : basis::max_active(sp_over_h_);
    norm_scale_ =
        config.kernel_normalization == KernelNormalization::kPeakOne ? 0.5 * config.sp_s : 1.0;
    coeff_.assign(static_cast<std::size_t>(n_) * Dof, Scalar(0));
    fourier_gain_.clear();
    z_now_.clear();
    z_lag_.clear();
    if (fourier_) {
      // sp/T is kept by change_period (sp keeps its ratio to h = T/N): the gains stay.
      fourier_gain_.resize(static_cast<std::size_t>(n_));
      for (int i = 0; i < n_; ++i) {
        fourier_gain_[i] =
            norm_scale_ * basis::fourier_gain((i + 1) / 2, config.sp_s / config.period_s);
      }
      z_now_.assign(static_cast<std::size_t>(n_), Value(0));
      z_lag_.assign(static_cast<std::size_t>(n_), Value(0));
    }
    if (table_from != nullptr && table_from != this && table_from->table_serves(cfg_, dt_)) {
      table_ = table_from->table_;
      row_first_ = table_from->row_first_;
      use_table_ = true;
    } else {
      build_table();
    }
    boundary_layer_ = config.boundary_layer > 0;
    has_limit_ = config.u_limit_a > 0;
    lead_ = static_cast<std::uint64_t>(config.lead_samples);
    lead_back_ = clock_.residue_offset(lead_);
    for (auto& sf : surface_) sf = SlidingSurface<Scalar>{};
    for (int lane = 0; lane < lanes::width_v<Scalar>; ++lane) set_gains(lane, config);
    fb_hold_.fill(Scalar(0));
    s_hold_.fill(Scalar(0));
    return InitStatus::kOk;
  }

  /// Whether two configurations give the same z table at the same sample time (init()'s
  /// table_from): the same N, basis, period_s, sp_s, kernel_normalization and
  /// max_table_entries. Real-time: yes.
  [[nodiscard]] static bool same_table(const SmlcConfig& a, const SmlcConfig& b) noexcept {
    return a.N == b.N && a.basis == b.basis && a.period_s == b.period_s && a.sp_s == b.sp_s &&
           a.kernel_normalization == b.kernel_normalization &&
           a.max_table_entries == b.max_table_entries;
  }

  /// Sets up a SIMD-lane controller (Scalar = Lanes<double, W>, smlc/kernel/simd_lanes.hpp):
  /// lane l runs configs[l]'s gains (K, Lambda, Gamma, Q, KL, boundary layer phi, leakage,
  /// limit) on the shared basis, phase clock and z table of configs[0]. Returns kBadOption
  /// (nothing changed) when configs.size() != W, or when a lane differs from configs[0] in
  /// N, basis, period_s, sp_s, kernel_normalization, lead_samples, allow_undersampled_basis,
  /// max_table_entries, or in whether a boundary layer or a limit is set; otherwise as init().
  /// Lane l then gives the same bits as a scalar controller initialised with configs[l].
  /// Real-time: no.
  InitStatus init_lanes(std::span<const SmlcConfig> configs, double sample_time_s,
                        const SlidingModeLearningController* table_from = nullptr) noexcept {
    if (configs.size() != static_cast<std::size_t>(lanes::width_v<Scalar>)) {
      return InitStatus::kBadOption;
    }
    const SmlcConfig& c0 = configs[0];
    for (const SmlcConfig& c : configs) {
      const InitStatus st = check_config(c, sample_time_s);
      if (st != InitStatus::kOk) return st;
      if (c.N != c0.N || c.basis != c0.basis || c.period_s != c0.period_s || c.sp_s != c0.sp_s ||
          c.kernel_normalization != c0.kernel_normalization || c.lead_samples != c0.lead_samples ||
          c.allow_undersampled_basis != c0.allow_undersampled_basis ||
          c.max_table_entries != c0.max_table_entries ||
          (c.boundary_layer > 0) != (c0.boundary_layer > 0) ||
          (c.u_limit_a > 0) != (c0.u_limit_a > 0)) {
        return InitStatus::kBadOption;
      }
    }
    const InitStatus st = init(c0, sample_time_s, table_from);
    if (st != InitStatus::kOk) return st;
    for (int lane = 0; lane < lanes::width_v<Scalar>; ++lane) {
      set_gains(lane, configs[static_cast<std::size_t>(lane)]);
    }
    return InitStatus::kOk;
  }

  /// One sample for n degrees of freedom: e in um, u out in A. Real-time: yes.
  /// With SIMD lanes every lane is a sample of its own run: a lane with a non-finite input takes
  /// the safe path below while the others run the law, selected per lane (same bits as scalar).
  /// The z table path with 1..kUnrolledActive active shape functions runs code compiled for
  /// that count (a switch, taken the same way at every call); the closed form and larger
  /// windows run the same law with a run-time count. Both give the same bits.
  lanes::status_t<Scalar> step(const Vec& error_um, Vec& u_out, Vec* s_out = nullptr,
                               Vec* w_out = nullptr) noexcept {
    if (use_table_) {
      if (plain_) return step_table<true>(error_um, u_out, s_out, w_out);
      return step_table<false>(error_um, u_out, s_out, w_out);
    }
    return step_impl<0, false>(error_um, u_out, s_out, w_out);
  }

  /// One sample, single degree of freedom. Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept requires(Dof == 1) {
    Vec e{error_um}, u, s, w;
    const lanes::status_t<Scalar> st = step(e, u, &s, &w);
    return {u[0], s[0], w[0], st};
  }

  /// Table windows with code of their own: 1..kUnrolledActive active shape functions.
  static constexpr int kUnrolledActive = 8;

  /// The K of step_fixed<K, plain_law()>() that step() runs now (the table path with
  /// K = active_count() in 1..kUnrolledActive), or 0 when step() runs the general law (closed
  /// form, a larger window). It changes only with init() and change_period(). Real-time: yes.
  [[nodiscard]] int fixed_active() const noexcept {
    return use_table_ && active_ >= 1 && active_ <= kUnrolledActive ? active_ : 0;
  }
  /// Whether step() runs the paper's plain law (no boundary layer, limit, leakage or lead).
  [[nodiscard]] bool plain_law() const noexcept { return plain_; }

  /// step() without its dispatch, for a caller that takes it once for many samples (the
  /// batched engine: one loop per K). Precondition: K == fixed_active() and
  /// kPlain == plain_law() (or kPlain false: the options then tested at run time). The same
  /// code as step() takes, so the same bits. Real-time: yes.
  template <int K, bool kPlain>
  [[nodiscard]] StepResult<Scalar> step_fixed(Scalar error_um) noexcept requires(Dof == 1) {
    static_assert(K >= 1 && K <= kUnrolledActive, "a table window of 1..8 active functions");
    Vec e{error_um}, u, s, w;
    const lanes::status_t<Scalar> st = step_impl<K, kPlain>(e, u, &s, &w);
    return {u[0], s[0], w[0], st};
  }

  /// Zeroes the learned coefficients, the integral, the derivative memory and the phase.
  void reset() noexcept {
    std::fill(coeff_.begin(), coeff_.end(), Scalar(0));
    for (auto& sf : surface_) sf.reset();
    fb_hold_.fill(Scalar(0));
    s_hold_.fill(Scalar(0));
    clock_.reset();
  }

  /// Tells the controller a new period T (spindle speed change, index pulse). The coefficients
  /// live on the normalised periodic axis and carry over; sp keeps its ratio to h = T/N; the
  /// phase is continuous. With peak-one normalisation the z scale (sp/2 of the period given to
  /// init()) is kept, so that the learned feedforward w~ is continuous across the change.
  /// Returns false (nothing changed) when T is not positive and finite, or when h = T/N would
  /// be shorter than dt without allow_undersampled_basis.
  /// Real-time: yes (O(1); from then on z is evaluated in closed form, without the table).
  bool change_period(double period_s) noexcept {
    if (!(period_s > 0) || !std::isfinite(period_s)) return false;
    if (!cfg_.allow_undersampled_basis && !basis_fits(cfg_, period_s, dt_)) return false;
    if (!clock_.change_period(dt_, period_s)) return false;
    cfg_.sp_s = sp_over_h_ * period_s / n_;
    cfg_.period_s = period_s;
    if constexpr (lanes::is_scalar_v<Scalar>) {
      leak_dt_ = Scalar(cfg_.leakage_per_s * dt_ * n_ / norm_scale_);
    }
    use_table_ = false;
    return true;
  }

  /// z_i at phase fraction f in [0, 1): writes the active window (first index, values).
  /// Used by plots and analysis with the kernel's own arithmetic. Real-time: yes.
  /// Fourier basis: every index 0 .. N-1, in order.
  int regressor(double fraction, std::span<int> index, std::span<double> z) const noexcept {
    if (fourier_) {
      const int count = std::min<int>(n_, static_cast<int>(std::min(index.size(), z.size())));
      for (int a = 0; a < count; ++a) {
        index[a] = a;
        z[a] = basis::fourier_z(fraction, a, fourier_gain_[a]);
      }
      return count;
    }
    const double x = fraction * static_cast<double>(n_);
    const long j0 = basis::first_active(x, sp_over_h_);
    const int count = std::min<int>(active_, static_cast<int>(std::min(index.size(), z.size())));
    for (int a = 0; a < count; ++a) {
      const long j = j0 + a;
      index[a] = wrap(j);
      z[a] = basis::z_at(x, j, sp_over_h_, norm_scale_);
    }
    return count;
  }

  // --- learned state, for saving and restoring (the io layer serialises it)
  [[nodiscard]] std::span<const Scalar> coefficients() const noexcept { return coeff_; }
  [[nodiscard]] std::span<Scalar> coefficients() noexcept { return coeff_; }
  [[nodiscard]] const SlidingSurface<Scalar>& surface(int d = 0) const noexcept {
    return surface_[d];
  }
  [[nodiscard]] SlidingSurface<Scalar>& surface(int d = 0) noexcept { return surface_[d]; }
  [[nodiscard]] const PhaseClock& clock() const noexcept { return clock_; }
  [[nodiscard]] PhaseClock& clock() noexcept { return clock_; }
  [[nodiscard]] const Vec& feedback_hold() const noexcept { return fb_hold_; }
  [[nodiscard]] Vec& feedback_hold() noexcept { return fb_hold_; }
  /// s of the last good sample (reported on a non-finite input).
  [[nodiscard]] const Vec& sliding_hold() const noexcept { return s_hold_; }
  [[nodiscard]] Vec& sliding_hold() noexcept { return s_hold_; }
  /// The z scale: 1 (unit area) or sp/2 in s (peak one).
  [[nodiscard]] double normalization_scale() const noexcept { return norm_scale_; }
  /// sp/h, the kernel span in knot spacings.
  [[nodiscard]] double span_over_spacing() const noexcept { return sp_over_h_; }
  [[nodiscard]] BasisKind basis_kind() const noexcept { return cfg_.basis; }
  [[nodiscard]] const SmlcConfig& config() const noexcept { return cfg_; }
  [[nodiscard]] double sample_time_s() const noexcept { return dt_; }
  [[nodiscard]] int active_count() const noexcept { return active_; }
  [[nodiscard]] bool uses_table() const noexcept { return use_table_; }
  /// Whether init(config, sample_time_s, this) copies this controller's z table (it is on one,
  /// for the same sample time and a configuration with the same table). Real-time: yes.
  [[nodiscard]] bool table_serves(const SmlcConfig& config, double sample_time_s) const noexcept {
    return use_table_ && dt_ == sample_time_s && same_table(cfg_, config);
  }
  /// Entries of the z table (phases per window x active count; 0 without a table).
  [[nodiscard]] std::size_t table_entries() const noexcept { return table_.size(); }
  [[nodiscard]] double phase_fraction() const noexcept { return clock_.fraction(); }

 private:
  using Mask = lanes::mask_t<Scalar>;
  using Value = lanes::value_t<Scalar>;  // table element: shared by all lanes

  // Lane `lane` of every gain from c (the same expressions for every Scalar).
  void set_gains(int lane, const SmlcConfig& c) noexcept {
    lanes::set_lane(k_, lane, c.K);
    lanes::set_lane(q_, lane, c.Q);
    lanes::set_lane(kl_dt_, lane, c.KL * dt_);
    lanes::set_lane(inv_phi_, lane, c.boundary_layer > 0 ? 1.0 / c.boundary_layer : 0.0);
    // Mean of z_i over a period is (sum_i z_i)/N = norm_scale/N: leak each active coefficient
    // in proportion to z_i so that its mean decay rate is sigma.
    lanes::set_lane(leak_dt_, lane, c.leakage_per_s * dt_ * n_ / norm_scale_);
    lanes::set_lane(limit_, lane, c.u_limit_a);
    for (auto& sf : surface_) {
      lanes::set_lane(sf.lambda, lane, c.Lambda);
      lanes::set_lane(sf.gamma, lane, c.Gamma);
      lanes::set_lane(sf.fs, lane, 1.0 / dt_);
      lanes::set_lane(sf.dt, lane, dt_);
    }
    learning_ = (kl_dt_ != Scalar(0)) | (leak_dt_ != Scalar(0));
    leaky_ = lanes::any(leak_dt_ != Scalar(0));
    plain_ = !boundary_layer_ && !has_limit_ && !leaky_ && lead_ == 0;
  }

  // The output on a non-finite input: learned feedforward plus the held feedback, limited.
  [[nodiscard]] Scalar safe_output(Scalar w, int d) const noexcept {
    Scalar u = w + fb_hold_[d];
    if (has_limit_) u = lanes::select(u > limit_, limit_, lanes::select(u < -limit_, -limit_, u));
    return u;
  }

  // The table path: code compiled for the active count (1..kUnrolledActive), and for the
  // paper's plain law (kPlain: no boundary layer, limit, leakage or lead; the options' tests
  // compiled out) or any options.
  template <bool kPlain>
  lanes::status_t<Scalar> step_table(const Vec& error_um, Vec& u_out, Vec* s_out,
                                     Vec* w_out) noexcept {
    switch (active_) {
      case 1:
        return step_impl<1, kPlain>(error_um, u_out, s_out, w_out);
      case 2:
        return step_impl<2, kPlain>(error_um, u_out, s_out, w_out);
      case 3:
        return step_impl<3, kPlain>(error_um, u_out, s_out, w_out);
      case 4:
        return step_impl<4, kPlain>(error_um, u_out, s_out, w_out);
      case 5:
        return step_impl<5, kPlain>(error_um, u_out, s_out, w_out);
      case 6:
        return step_impl<6, kPlain>(error_um, u_out, s_out, w_out);
      case 7:
        return step_impl<7, kPlain>(error_um, u_out, s_out, w_out);
      case 8:
        return step_impl<8, kPlain>(error_um, u_out, s_out, w_out);
      default:
        return step_impl<0, false>(error_um, u_out, s_out, w_out);
    }
  }

  struct Window {
    int i0;          // wrapped index of the first active shape function
    const Value* z;  // table row (when table mode) or nullptr
    double x;        // position in units of h (closed form)
    long j0;         // unwrapped first index (closed form)
  };

  // The law of step() for K active shape functions from the table (K = 1..kUnrolledActive), or
  // any window, table or closed form (K = 0: count active_ at run time). kPlain: the options
  // are known to be off (plain_), so their tests are constants.
  template <int K, bool kPlain>
  lanes::status_t<Scalar> step_impl(const Vec& error_um, Vec& u_out, Vec* s_out,
                                    Vec* w_out) noexcept {
    Mask finite = lanes::is_finite(error_um[0]);
    for (int d = 1; d < Dof; ++d) finite = finite & lanes::is_finite(error_um[d]);
    const Window now = window<K>(false);
    Vec w;
    feedforward<K>(now, w);
    if constexpr (lanes::is_scalar_v<Scalar>) {
      if (!finite) [[unlikely]] {
        return step_nonfinite(w, u_out, s_out, w_out);
      }
    } else {
      // The common sample where every lane is finite runs the law with the per-lane selects of
      // the safe path folded away (the same values as the mixed path with every lane taken).
      if (!lanes::all(finite)) [[unlikely]] {
        if (lanes::none(finite)) return step_nonfinite(w, u_out, s_out, w_out);
        return step_mixed<K, kPlain>(error_um, u_out, s_out, w_out, now, w, finite);
      }
    }
    return step_law<K, kPlain, true>(error_um, u_out, s_out, w_out, now, w, Mask(true));
  }

  // A lane sample where some lanes' inputs are finite and others not: the law with the
  // non-finite lanes kept on the safe path. Out of line: it is the rare path. Every vector
  // argument by reference: this function is compiled for the translation unit's target while
  // its callers may be AVX-512 clones (the batched loop's target_clones), and a 64-byte vector
  // passed by value goes in a zmm register from an AVX-512 caller but on the stack to a
  // baseline callee (the psABI note "parameters with 64-byte alignment"): the mask by value read
  // garbage there and broke every lane from the first mixed sample on
  // (Lanes.SmlcStepFromAnAvx512CloneMatchesScalar).
  template <int K, bool kPlain>
  [[gnu::noinline]] lanes::status_t<Scalar> step_mixed(const Vec& error_um, Vec& u_out, Vec* s_out,
                                                       Vec* w_out, const Window& now, const Vec& w,
                                                       const Mask& finite) noexcept {
    return step_law<K, kPlain, false>(error_um, u_out, s_out, w_out, now, w, finite);
  }

  // The law once the window and w are known, for the lanes in `finite` (kAllFinite: all of
  // them, a constant; a scalar always, step_nonfinite having taken its other case).
  template <int K, bool kPlain, bool kAllFinite>
  [[gnu::always_inline]] inline lanes::status_t<Scalar> step_law(const Vec& error_um, Vec& u_out,
                                                                 Vec* s_out, Vec* w_out,
                                                                 const Window& now, const Vec& w,
                                                                 Mask finite_lanes) noexcept {
    const Mask finite = kAllFinite ? Mask(true) : finite_lanes;
    const bool has_limit = !kPlain && has_limit_;
    Vec s;
    std::array<typename SlidingSurface<Scalar>::Candidate, Dof> cand;
    Mask saturated = false;
    for (int d = 0; d < Dof; ++d) {
      cand[d] = surface_[d].evaluate(error_um[d]);
      s[d] = cand[d].s;
      Scalar u =
          control_law(w[d], k_, s[d], q_, switching(s[d], inv_phi_, !kPlain && boundary_layer_));
      if (has_limit) {
        const Mask over = u > limit_;
        const Mask under = u < -limit_;
        u = lanes::select(over, limit_, lanes::select(under, -limit_, u));
        saturated = saturated | over | under;
      }
      // Lanes with a non-finite input (none for a scalar here) keep the safe path's values.
      u_out[d] = lanes::select(finite, u, safe_output(w[d], d));
      fb_hold_[d] = lanes::select(finite, u - w[d], fb_hold_[d]);
      s_hold_[d] = lanes::select(finite, s[d], s_hold_[d]);
      if (s_out) (*s_out)[d] = s_hold_[d];
      if (w_out) (*w_out)[d] = w[d];
    }
    // With K_L = 0 and no leakage nothing is learned: skipping the update keeps the
    // coefficients exactly zero even when s overflows (0 * inf would be NaN), so the SMLC
    // stays bit-identical to the PD (DESIGN.md section 2).
    const Mask learn = finite & !saturated & learning_;
    if (lanes::any(learn)) adapt<K, kPlain>(kPlain || lead_ == 0 ? now : window<K>(true), s, learn);
    for (int d = 0; d < Dof; ++d) surface_[d].commit(error_um[d], cand[d], saturated, finite);
    clock_.advance();
    return lanes::make_status(finite, saturated);
  }

  // Safe output on a sample with no finite input (in any lane): learned feedforward at the
  // current phase, feedback held; state frozen (DESIGN.md section 4). The actuator limit still
  // applies to the safe output. Out of line: it is the rare path.
  [[gnu::noinline]] lanes::status_t<Scalar> step_nonfinite(const Vec& w, Vec& u_out, Vec* s_out,
                                                           Vec* w_out) noexcept {
    for (int d = 0; d < Dof; ++d) {
      u_out[d] = safe_output(w[d], d);
      surface_[d].restart_derivative = true;
      if (s_out) (*s_out)[d] = s_hold_[d];
      if (w_out) (*w_out)[d] = w[d];
    }
    clock_.advance();
    return lanes::make_status(Mask(false), Mask(false));
  }

  [[nodiscard]] int wrap(long j) const noexcept {
    long r = j % n_;
    if (r < 0) r += n_;
    return static_cast<int>(r);
  }

  // The window of the current sample, or of the sample lead_ earlier (lagged). K > 0: the
  // table row (the lag's residue offset precomputed at init: no division per sample).
  template <int K>
  [[nodiscard]] Window window(bool lagged) const noexcept {
    if constexpr (K > 0) {
      const std::uint64_t row = lagged ? clock_.residue_back(lead_back_) : clock_.residue();
      return {row_first_[row], &table_[row * static_cast<std::size_t>(K)], 0.0, 0};
    } else {
      if (use_table_) {
        const std::uint64_t row = lagged ? clock_.residue_back(lead_back_) : clock_.residue();
        return {row_first_[row], &table_[row * static_cast<std::size_t>(active_)], 0.0, 0};
      }
      const double f = lagged ? clock_.fraction_before(lead_) : clock_.fraction();
      if (fourier_) {  // global support: all N values, into the buffer of this window
        Value* z = lagged ? z_lag_.data() : z_now_.data();
        for (int a = 0; a < n_; ++a) z[a] = Value(basis::fourier_z(f, a, fourier_gain_[a]));
        return {0, z, 0.0, 0};
      }
      const double x = f * static_cast<double>(n_);
      const long j0 = basis::first_active(x, sp_over_h_);
      return {wrap(j0), nullptr, x, j0};
    }
  }

  template <int K>
  [[nodiscard]] Scalar z_of(const Window& win, int a) const noexcept {
    if constexpr (K > 0) {
      return Scalar(win.z[a]);
    } else {
      if (win.z) return win.z[a];
      return Scalar(basis::z_at(win.x, win.j0 + a, sp_over_h_, norm_scale_));
    }
  }

  // w = sum over the window of c_i z_i, in window order (a = 0 first), from w = 0.
  template <int K>
  void feedforward(const Window& win, Vec& w) const noexcept {
    w.fill(Scalar(0));
    if constexpr (K > 0) {
      if (win.i0 + K <= n_) {  // the window does not wrap: contiguous coefficients
        const Scalar* c = &coeff_[static_cast<std::size_t>(win.i0) * Dof];
        for (int a = 0; a < K; ++a) {
          const Scalar z = z_of<K>(win, a);
          for (int d = 0; d < Dof; ++d) w[d] = w[d] + c[a * Dof + d] * z;
        }
        return;
      }
    }
    const int count = K > 0 ? K : active_;
    int i = win.i0;
    for (int a = 0; a < count; ++a) {
      const Scalar z = z_of<K>(win, a);
      const Scalar* c = &coeff_[static_cast<std::size_t>(i) * Dof];
      for (int d = 0; d < Dof; ++d) w[d] = w[d] + c[d] * z;
      i = (i + 1 == n_) ? 0 : i + 1;
    }
  }

  // The gains of the coefficient update, copied out of the object: the coefficient stores
  // could alias the members, which would make the compiler reload them after every store.
  struct AdaptGains {
    Scalar kl_dt, leak_dt;
    Mask learn, leak;
    bool leaky;
  };

  // One coefficient's update (learning, then leakage), the lanes in `learn` only.
  template <bool kPlain>
  static void adapt_one(Scalar* c, Scalar z, const Vec& s, const AdaptGains& g) noexcept {
    for (int d = 0; d < Dof; ++d) {
      c[d] = lanes::select(g.learn, c[d] - g.kl_dt * z * s[d], c[d]);
      if (!kPlain && g.leaky) c[d] = lanes::select(g.leak, c[d] - g.leak_dt * z * c[d], c[d]);
    }
  }

  // Coefficient update of the lanes in `learn` (a scalar calls it only when learn is true).
  template <int K, bool kPlain>
  void adapt(const Window& win, const Vec& s, Mask learn) noexcept {
    const Mask leak = learn & (leak_dt_ != Scalar(0));
    const AdaptGains g{kl_dt_, leak_dt_, learn, leak, !kPlain && leaky_};
    const int n = n_;
    Scalar* const base = coeff_.data();
    if constexpr (K > 0) {
      if (win.i0 + K <= n) {  // contiguous
        Scalar* c = base + static_cast<std::size_t>(win.i0) * Dof;
        for (int a = 0; a < K; ++a) adapt_one<kPlain>(c + a * Dof, z_of<K>(win, a), s, g);
        return;
      }
    }
    const int count = K > 0 ? K : active_;
    int i = win.i0;
    for (int a = 0; a < count; ++a) {
      adapt_one<kPlain>(base + static_cast<std::size_t>(i) * Dof, z_of<K>(win, a), s, g);
      i = (i + 1 == n) ? 0 : i + 1;
    }
  }

  void build_table() {
    use_table_ = false;
    table_.clear();
    row_first_.clear();
    if (!clock_.is_rational()) return;
    const std::uint64_t p = clock_.phases_per_window();
    if (static_cast<double>(p) * active_ > static_cast<double>(cfg_.max_table_entries)) return;
    table_.resize(p * static_cast<std::size_t>(active_));
    row_first_.resize(p);
    PhaseClock probe = clock_;
    probe.reset();
    for (std::uint64_t r = 0; r < p; ++r) {
      // The same arithmetic as the closed-form path, so both give the same bits.
      if (fourier_) {
        row_first_[probe.residue()] = 0;
        for (int a = 0; a < active_; ++a) {
          table_[probe.residue() * static_cast<std::size_t>(active_) + a] =
              Value(basis::fourier_z(probe.fraction(), a, fourier_gain_[a]));
        }
        probe.advance();
        continue;
      }
      const double x = probe.fraction() * static_cast<double>(n_);
      const long j0 = basis::first_active(x, sp_over_h_);
      row_first_[probe.residue()] = wrap(j0);
      for (int a = 0; a < active_; ++a) {
        table_[probe.residue() * static_cast<std::size_t>(active_) + a] =
            Value(basis::z_at(x, j0 + a, sp_over_h_, norm_scale_));
      }
      probe.advance();
    }
    use_table_ = true;
  }

  SmlcConfig cfg_{};
  double dt_ = 1.0;
  PhaseClock clock_{};
  int n_ = 2;
  double sp_over_h_ = 0.0;
  int active_ = 2;
  double norm_scale_ = 1.0;
  std::vector<Scalar> coeff_;         // c_i, N x Dof, A
  std::vector<Value> table_;          // z per sample phase (rational clock), P x active
  std::vector<int> row_first_;        // first active index per sample phase
  bool fourier_ = false;              // BasisKind::kFourier: N = 2H + 1 global regressors
  std::vector<double> fourier_gain_;  // G_h x norm_scale per coefficient (Fourier)
  mutable std::vector<Value> z_now_;  // closed-form Fourier regressor of the current sample
  mutable std::vector<Value> z_lag_;  // ... and of the sample lead_ earlier
  bool use_table_ = false;
  Scalar k_{}, q_{}, kl_dt_{}, inv_phi_{}, leak_dt_{}, limit_{};
  bool boundary_layer_ = false;
  bool has_limit_ = false;
  Mask learning_ = false;  // K_L > 0 or leakage > 0 (per lane)
  bool leaky_ = false;     // leakage > 0 (in any lane)
  bool plain_ = false;     // no boundary layer, limit, leakage or lead: step_impl<K, true>
  std::uint64_t lead_ = 0;
  std::uint64_t lead_back_ = 0;  // residue offset of lead_ samples (rational clock)
  std::array<SlidingSurface<Scalar>, Dof> surface_{};
  Vec fb_hold_{};
  Vec s_hold_{};
};

}  // namespace smlc
