#pragma once
/// Disturbance generators: the composite sinusoid of Eq. (23) with any fundamental and harmonic
/// set, a repeatable-runout table, and seeded white noise. A SignalGenerator sums any number of
/// them and produces the sample sequence at the controller rate, block by block (the simulator
/// samples the disturbance at t_k = k dt and holds it with u: DESIGN.md sections 2 and 4).
///
/// Phase. A periodic component of fundamental f0 has the phase fraction of sample k computed
/// from the integer sample count, never accumulated in floating point: exactly ((k Q) mod P)/P
/// when fs/f0 = P/Q with a small denominator Q (then the component is tabulated over its P
/// samples), otherwise from a 64-bit fixed-point accumulator in units of 2^-64 period whose
/// increment round(2^64 f0 dt) is off by at most 2^-65 period per sample (a drift below
/// n 2^-65 periods after n samples). Harmonic h of a component uses (h x phase) mod 1, exact in
/// both representations.
///
/// Reproducibility. White noise stream i of a generator seeded with `seed` draws from
/// std::mt19937_64(derive_seed(seed, stream_id)) through PortableNormal (random.hpp): the same
/// seed gives bit-identical noise on every platform. The periodic parts use std::sin at setup
/// (tabulated) or per sample (untabulated), so their last bit follows the C library.
///
/// Units: whatever the signal is (A for input disturbances, um for sensor noise); time in s,
/// frequencies in Hz, phases in rad.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "smlc/disturbance/random.hpp"

namespace smlc {

/// One harmonic of a composite sinusoid: amplitude sin(2 pi order f0 t + phase_rad).
struct Harmonic {
  friend bool operator==(const Harmonic&, const Harmonic&) = default;
  int order = 1;           ///< h >= 1: multiple of the fundamental
  double amplitude = 0.0;  ///< peak amplitude (signal unit)
  double phase_rad = 0.0;  ///< phase at t = 0, rad
};

/// Eq. (23) generalised: bias + sum_h a_h sin(2 pi h f0 t + phi_h).
struct CompositeSinusoid {
  friend bool operator==(const CompositeSinusoid&, const CompositeSinusoid&) = default;
  double f0_hz = 60.0;  ///< fundamental (the disturbance's, key f0_hz; not the controller's T)
  double bias = 0.0;    ///< constant part (signal unit)
  std::vector<Harmonic> harmonics;
};

/// Eq. (23) of the paper: d_1(t) = scale (0.1 + sin th + 0.5 sin 2 th + 0.25 sin 4 th),
/// th = 2 pi f0 t; scale = 0.01 A in the paper.
[[nodiscard]] CompositeSinusoid eq23_disturbance(double f0_hz = 60.0, double scale = 0.01);

/// Repeatable runout: the samples of one period (equally spaced in phase, samples[0] at phase 0)
/// of fundamental f0, linearly interpolated and periodic.
struct RunoutTable {
  friend bool operator==(const RunoutTable&, const RunoutTable&) = default;
  double f0_hz = 60.0;
  std::vector<double> samples;  ///< at least 2
};

/// A runout table of one value per sample (per servo sector on a disk: one PES sample per
/// sector), repeated every values.size() samples: sample k takes values[k mod size], with no
/// interpolation (the IEEJ benchmark's RRO table).
struct SectorTable {
  friend bool operator==(const SectorTable&, const SectorTable&) = default;
  std::vector<double> values;  ///< at least 1
};

/// One second-order resonant filter of shaped noise: H(s) = 2 zeta w^2 / (s^2 + 2 zeta w s + w^2),
/// w = 2 pi frequency_hz (unit gain at resonance), ZOH-discretised at the generator's rate and
/// driven by gain x n[k], n unit white noise from stream `stream_id`.
struct Resonance {
  friend bool operator==(const Resonance&, const Resonance&) = default;
  double frequency_hz = 1000.0;
  double damping = 0.01;        ///< zeta, in (0, 1)
  double gain = 0.0;            ///< the drive's standard deviation per sample (signal unit)
  std::uint64_t stream_id = 0;  ///< random stream: seeded with derive_seed(seed, stream_id)
};

/// Shaped noise (disk flutter): the sum of independent resonant filters, each driven by its own
/// white noise. Filter states start at zero. Output y[k] = C x[k] of each filter (a ZOH
/// discretisation is strictly proper: y[k] depends on the drive up to k - 1).
struct ShapedNoise {
  friend bool operator==(const ShapedNoise&, const ShapedNoise&) = default;
  std::vector<Resonance> filters;
};

/// Zero-mean Gaussian white noise, one independent value per controller sample.
struct WhiteNoise {
  friend bool operator==(const WhiteNoise&, const WhiteNoise&) = default;
  double std_dev = 0.0;         ///< standard deviation (signal unit)
  std::uint64_t stream_id = 0;  ///< random stream: seeded with derive_seed(seed, stream_id)
};

/// A sum of components. Periodic components are indexed in this order: sinusoids first, then
/// runout tables (the index events use).
struct SignalSpec {
  friend bool operator==(const SignalSpec&, const SignalSpec&) = default;
  std::vector<CompositeSinusoid> sinusoids;
  std::vector<RunoutTable> runouts;
  std::vector<WhiteNoise> noises;
  std::vector<SectorTable> sector_tables;  ///< not indexed by events
  std::vector<ShapedNoise> shaped;         ///< not indexed by events
  [[nodiscard]] bool empty() const noexcept {
    return sinusoids.empty() && runouts.empty() && noises.empty() && sector_tables.empty() &&
           shaped.empty();
  }
  /// Whether the signal draws from its seed (white or shaped noise): else it is the same for
  /// every seed.
  [[nodiscard]] bool draws_noise() const noexcept { return !noises.empty() || !shaped.empty(); }
  [[nodiscard]] int periodic_count() const noexcept {
    return static_cast<int>(sinusoids.size() + runouts.size());
  }
};

/// Every problem with a signal spec at once, as "<prefix>.<field>: value: rule" lines.
/// Checks: f0 > 0 and below Nyquist for every harmonic, orders >= 1, finite amplitudes and
/// phases, std_dev >= 0, at least two runout samples, all finite.
[[nodiscard]] std::vector<std::string> find_signal_problems(const SignalSpec& spec,
                                                            double sample_rate_hz,
                                                            const std::string& prefix);

/// The generator of one signal. init() allocates (tables); fill() and the change methods never
/// allocate. Not copyable across threads while in use; copies are independent generators.
class SignalGenerator {
 public:
  SignalGenerator() = default;
  /// Throws std::invalid_argument with every problem (see find_signal_problems).
  SignalGenerator(const SignalSpec& spec, double sample_rate_hz, std::uint64_t seed,
                  const std::string& name = "disturbance");

  /// Writes the next out.size() samples (k = position() .. position() + size - 1) and advances.
  /// Real-time: yes (allocation-free).
  void fill(std::span<double> out) noexcept;
  /// The next sample alone (equivalent to fill of size 1).
  double next() noexcept;

  /// Multiplies periodic component `index` (-1: all) by `factor` from the next sample on
  /// (an amplitude step). Returns false for a bad index or a non-finite factor.
  bool scale(int index, double factor) noexcept;
  /// Advances the phase of periodic component `index` (-1: all) by delta_rad of its
  /// fundamental (harmonic h moves by h delta: a time shift of the waveform), from the next
  /// sample on. Returns false for a bad index or a non-finite delta.
  bool phase_jump(int index, double delta_rad) noexcept;
  /// Changes the fundamental of periodic component `index` (-1: all) with the phase kept
  /// continuous (the component continues in fixed point). Returns false on a bad index or a
  /// frequency not in (0, fs/(2 max order)).
  bool set_frequency(int index, double f0_hz) noexcept;

  /// A copy whose noise streams (white and shaped) restart from `seed`; the periodic
  /// components, tables, filter states and position are copied as they are. On a generator
  /// that has not run, it is the generator constructed with `seed`, without building its
  /// tables again (the single simulator keeps one per thread for a sweep's runs).
  /// Real-time: no (copies the tables).
  [[nodiscard]] SignalGenerator with_seed(std::uint64_t seed) const;

  [[nodiscard]] std::int64_t position() const noexcept { return k_; }
  [[nodiscard]] bool empty() const noexcept {
    return periodic_.empty() && noise_.empty() && tables_.empty() && resonators_.empty();
  }

 private:
  struct Periodic {
    bool is_table_waveform = false;  // runout (true) or sinusoid (false)
    double bias = 0.0;
    std::vector<Harmonic> harmonics;  // sinusoid
    std::vector<double> samples;      // runout
    double f0_hz = 0.0;
    double scale = 1.0;
    // rational mode (tabulated)
    bool tabulated = false;
    std::uint64_t p = 0, q = 0, residue = 0;
    std::vector<double> table;
    // fixed-point mode
    std::uint64_t acc = 0, inc = 0;
  };
  struct Noise {
    double std_dev = 0.0;
    std::uint64_t stream_id = 0;
    PortableNormal normal;
  };
  struct Table {
    std::vector<double> values;
    std::size_t pos = 0;
  };
  // One ZOH-discretised resonance: x+ = Phi x + g n, y = c x (2 states).
  struct Resonator {
    double phi[2][2] = {{0, 0}, {0, 0}};
    double g[2] = {0, 0};
    double c[2] = {0, 0};
    double x[2] = {0, 0};
    std::uint64_t stream_id = 0;
    PortableNormal normal;
  };

  static double waveform(const Periodic& c, std::uint64_t phase_u64) noexcept;
  static double waveform_rational(const Periodic& c, std::uint64_t r) noexcept;
  void to_fixed_point(Periodic& c) noexcept;
  [[nodiscard]] static std::uint64_t increment(double f0_hz, double dt) noexcept;

  double dt_ = 1.0;
  double fs_ = 1.0;
  std::int64_t k_ = 0;
  std::vector<Periodic> periodic_;
  std::vector<Noise> noise_;
  std::vector<Table> tables_;
  std::vector<Resonator> resonators_;
};

/// The ZOH discretisation of one resonance at sample time dt: Phi (row-major 2x2), Gamma (for a
/// unit drive) and C of the continuous realisation x = [position; velocity], A = [0 1; -w^2
/// -2 zeta w], B = [0; 2 zeta w^2], C = [1 0]. Throws std::invalid_argument on a bad resonance.
struct ResonatorMatrices {
  double phi[2][2];
  double gamma[2];
  double c[2];
};
[[nodiscard]] ResonatorMatrices discretize_resonance(const Resonance& r, double dt);

}  // namespace smlc
