#pragma once
/// Metrics of a tracking-error record as the field measures them (DESIGN.md section 7) and as
/// summary.json reports them (DESIGN.md section 6). Units: error in um, current in A, time in s.
///
/// Windows. The disturbance period T (s) and the sample rate fs (Hz) define
///  - learning period j (1-based) = the samples ceil((j-1) fs T) <= k < ceil(j fs T);
///  - the repeat window: the P samples after which the sample phases repeat, where fs T = P/Q
///    with a small denominator Q (100 kHz x 1/60 s = 5000/3: P = 5000 samples = Q = 3 periods).
///    Every harmonic of 1/T completes a whole number of cycles in it, so projections do not leak;
///  - the steady window: the last whole repeat windows covering at least 3 periods;
///  - the synchronous-averaging window: the last half of the record in whole repeat windows (at
///    least two when the record holds two), for the RPE/NRPE split.
/// When fs T has no small-denominator rational form, the repeat window is the nearest whole
/// number of samples to 3 periods and `repeat_window_exact` is false (projections then leak by
/// the rounding, at most half a sample per window).
/// Real-time: no (analysis code; allocates).
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace smlc::analysis {

/// The sampling geometry of a record: sample rate, disturbance period, and the windows above.
struct RecordGeometry {
  double sample_rate_hz = 0;        ///< fs
  double period_s = 0;              ///< T, the disturbance period (1/f0)
  std::int64_t window_samples = 0;  ///< P: samples per repeat window
  std::int64_t window_periods = 0;  ///< Q: periods per repeat window
  bool repeat_window_exact = true;  ///< fs T = P/Q exactly (to 1e-9 relative)
};

/// Computes P and Q (see above). Throws std::invalid_argument naming the argument when fs or T
/// is not positive and finite, or when T spans fewer than 2 samples.
[[nodiscard]] RecordGeometry record_geometry(double sample_rate_hz, double period_s);

/// First sample of learning period j (0-based j: period j+1 in outputs): ceil(j fs T), exact in
/// integers when the window is exact.
[[nodiscard]] std::int64_t period_start(const RecordGeometry& g, std::int64_t j);
/// Number of complete learning periods in n samples.
[[nodiscard]] std::int64_t complete_periods(const RecordGeometry& g, std::int64_t n);

/// The samples [begin, end) of the steady window of a record of n samples: the last whole
/// repeat windows covering at least 3 periods (all the whole windows there are when fewer fit;
/// empty when not even one fits).
struct SampleRange {
  std::int64_t begin = 0;
  std::int64_t end = 0;
  [[nodiscard]] std::int64_t size() const noexcept { return end - begin; }
};
[[nodiscard]] SampleRange steady_window(const RecordGeometry& g, std::int64_t n);
/// The last half of the record in whole repeat windows, at least two windows when n holds two.
[[nodiscard]] SampleRange averaging_window(const RecordGeometry& g, std::int64_t n);

/// Root mean square of x over [r.begin, r.end); NaN for an empty range.
[[nodiscard]] double rms(std::span<const double> x, SampleRange r);
/// max - min over the range; NaN for an empty range.
[[nodiscard]] double peak_to_peak(std::span<const double> x, SampleRange r);
/// max |x| over the range; NaN for an empty range.
[[nodiscard]] double peak_abs(std::span<const double> x, SampleRange r);

/// Amplitude (peak, same unit as x) of the component at frequency_hz by projection over the
/// range: |2/L sum x[k] e^{-j 2 pi f k/fs}| (for f = 0: the mean, signed). Exact (no leakage)
/// for a harmonic of 1/T over whole repeat windows. The angle is reduced in integers when the
/// geometry is exact and f is a harmonic, so long windows lose no precision.
[[nodiscard]] double harmonic_amplitude(std::span<const double> x, SampleRange r,
                                        const RecordGeometry& g, double frequency_hz);

/// Repeatable / non-repeatable split by synchronous averaging (IEEJ HDD benchmark): RPE = the
/// per-phase mean over the repeat windows of the range, NRPE = x - RPE.
struct RepeatableSplit {
  double rpe_peak_to_peak = 0;  ///< max - min of the RPE over one window
  double nrpe_3sigma = 0;       ///< 3 x the standard deviation of the NRPE
  std::int64_t windows = 0;     ///< repeat windows averaged
};
/// Throws std::invalid_argument when the range is not a whole number (>= 1) of windows.
[[nodiscard]] RepeatableSplit repeatable_split(std::span<const double> x, SampleRange r,
                                               const RecordGeometry& g);

/// The IEEJ HDD benchmark's repeatable / non-repeatable split of a position error signal (PES)
/// over whole revolutions (DESIGN.md section 6, docs/results.md). The samples k <
/// discard_samples are dropped; the rest is cut into whole revolutions of `sectors` samples
/// (sector j = position within the revolution of the kept samples, j = (k - discard) mod
/// sectors); a trailing part revolution is not used. With R revolutions:
///   RPE[j] = mean over the R revolutions of PES at sector j;  NRPE = PES - RPE;
///   rpe_pp = max_j RPE[j] - min_j RPE[j];
///   nrpe_3sigma = 3 sqrt(mean over j of the sample variance (divisor R - 1) of PES at j);
///   pes_3sigma = 3 x the sample standard deviation (divisor R sectors - 1) of the PES used.
/// A "revolution" is the metrics' repeat window (P samples = Q disturbance periods, Q = 1 when
/// fs/f0 is a whole number, as on a disk with one sample per servo sector).
struct RepeatableMetrics {
  std::int64_t sectors = 0;          ///< samples per revolution
  std::int64_t discard_samples = 0;  ///< samples dropped at the start
  std::int64_t revolutions = 0;      ///< whole revolutions used
  std::vector<double> rpe;           ///< RPE per sector (sector 0 first)
  double rpe_pp = 0;                 ///< max - min of the RPE
  double nrpe_3sigma = 0;            ///< 3 sqrt(mean per-sector sample variance)
  double pes_3sigma = 0;             ///< 3 x sample standard deviation of the PES used
};

/// The split above, streamed: add() takes the PES in order, block by block, and keeps one
/// revolution and O(sectors) sums (per-sector running mean and sum of squared deviations,
/// Welford's update at each completed revolution), so a long run keeps no record.
class RepeatableAccumulator {
 public:
  /// Throws std::invalid_argument when sectors < 1 or discard_samples < 0.
  RepeatableAccumulator(std::int64_t sectors, std::int64_t discard_samples);
  void add(std::span<const double> pes);
  [[nodiscard]] std::int64_t revolutions() const noexcept { return revolutions_; }
  /// nullopt when fewer than 2 whole revolutions were kept (no sample variance).
  [[nodiscard]] std::optional<RepeatableMetrics> finish() const;

 private:
  std::int64_t sectors_ = 0, discard_ = 0, seen_ = 0, revolutions_ = 0;
  std::vector<double> current_, mean_, m2_;
  std::int64_t filled_ = 0;
};

/// Peak amplitude of the RPE's Fourier component of `cycles` whole cycles per revolution:
/// (2 / sectors) |sum_j RPE[j] e^{-2 pi i cycles j / sectors}| (the mean for cycles = 0), in the
/// RPE's unit. With a revolution of Q disturbance periods, harmonic n of f0 is cycles = n Q.
/// Throws std::invalid_argument when cycles is not in 0 .. sectors/2.
[[nodiscard]] double rpe_harmonic_amplitude(const RepeatableMetrics& m, std::int64_t cycles);

/// The same in one call on a whole record.
[[nodiscard]] std::optional<RepeatableMetrics> repeatable_metrics(std::span<const double> pes,
                                                                  std::int64_t sectors,
                                                                  std::int64_t discard_samples);

/// One-sided power spectral density by Welch's method: Hann window (periodic, as
/// scipy.signal.get_window("hann")), 50 % overlap, each segment's mean removed, density scaling
/// (x unit^2/Hz), as scipy.signal.welch with its defaults apart from nperseg. FFT: Eigen's FFT
/// module (kissfft backend).
struct Psd {
  std::vector<double> frequency_hz;
  std::vector<double> density;  ///< unit^2/Hz
  std::int64_t segment_samples = 0;
};
/// segment_samples 0: 256 (scipy's default); at most n (fewer samples: one segment of n).
/// Throws std::invalid_argument when fewer than 2 samples are given.
[[nodiscard]] Psd welch_psd(std::span<const double> x, double sample_rate_hz,
                            std::int64_t segment_samples = 0);

/// welch_psd() fed sample by sample: n samples announced at construction, each segment
/// transformed when its last sample arrives, holding one segment and a half of samples. The
/// same arithmetic in the same order as welch_psd() (which is this class fed at once).
class WelchAccumulator {
 public:
  /// Throws std::invalid_argument as welch_psd() does.
  WelchAccumulator(std::int64_t n, double sample_rate_hz, std::int64_t segment_samples = 0);
  WelchAccumulator(WelchAccumulator&&) noexcept;
  WelchAccumulator& operator=(WelchAccumulator&&) noexcept;
  ~WelchAccumulator();
  /// The next samples (at most n in all; more are ignored).
  void add(std::span<const double> x);
  /// The spectrum; throws std::logic_error before all n samples were added.
  [[nodiscard]] Psd finish() const;
  /// Samples held (bounded by the segment length, whatever n).
  [[nodiscard]] std::size_t held_samples() const noexcept { return buffer_.size(); }

 private:
  void transform();
  std::int64_t n_ = 0, len_ = 0, step_ = 0, segments_ = 0, done_ = 0, seen_ = 0;
  double sample_rate_hz_ = 0, wsum2_ = 0;
  std::vector<double> window_, buffer_, acc_;
  struct Fft;
  std::unique_ptr<Fft> fft_;
};
/// The segment length smlc uses for its spectra: the smallest power of two >= 4 fs T, so the
/// resolution is at most f0/4.
[[nodiscard]] std::int64_t default_segment_samples(const RecordGeometry& g);

/// Frequency key of summary.json's harmonics_um: the shortest plain decimal string that reads
/// back as the same double ("60", "7.5", "0" for the bias); never an exponent.
[[nodiscard]] std::string frequency_key(double frequency_hz);

/// The metrics of one controller's record, as summary.json names them (DESIGN.md section 6).
struct ControllerMetrics {
  std::vector<double> period_rms_um;           ///< per complete learning period, period 1 first
  std::vector<double> period_peak_to_peak_um;  ///< per complete learning period
  std::optional<double> steady_rms_um;         ///< over the steady window
  std::optional<double> peak_to_peak_um;       ///< over the steady window
  std::optional<double> three_sigma_um;        ///< 3 x standard deviation over the steady window
  std::map<double, double> harmonics_um;       ///< frequency (Hz) -> peak amplitude, steady window
  std::optional<int> periods_to_10pct;         ///< 1-based; see periods_below()
  std::optional<int> periods_to_1pct;
  std::optional<double> u_rms_a;              ///< control current RMS over the steady window
  std::optional<double> u_peak_a;             ///< max |u| over the whole record
  std::optional<double> rpe_peak_to_peak_um;  ///< synchronous averaging window
  std::optional<double> nrpe_3sigma_um;
  /// The IEEJ split of the PES over whole revolutions after the stated discard (set by the
  /// scenario runner from the streamed PES; nullopt when not computed or too short).
  std::optional<RepeatableMetrics> repeatable;
  std::int64_t steady_begin = 0;  ///< steady window, samples
  std::int64_t steady_end = 0;
};

/// 1-based period from which every complete period's RMS stays below `threshold` to the end of
/// the record; nullopt if the last one is not below (or there is none).
[[nodiscard]] std::optional<int> periods_below(std::span<const double> period_rms,
                                               double threshold);

/// All metrics but periods_to_* (they need the baseline): error e (true error, plant output
/// minus reference) and current u over the same samples, the harmonics to measure (Hz; the bias
/// "0" is always included). A record that stops early (divergence) gives the metrics of its
/// complete periods and windows; windows that do not fit are nullopt.
[[nodiscard]] ControllerMetrics compute_metrics(std::span<const double> e_um,
                                                std::span<const double> u_a,
                                                const RecordGeometry& g,
                                                std::span<const double> harmonics_hz);

/// The same metrics from a record streamed block by block (the simulator's on_block), in
/// memory that does not grow with the record: the samples of the steady window (whole repeat
/// windows covering 3 periods), per-phase sums over the averaging window (synchronous
/// averaging, the NRPE's variance by Welford's update per phase) and, when asked for, the
/// Welch spectrum of the record's last averaging-window length streamed (WelchAccumulator).
/// compute_metrics() is this class fed in one block. The window metrics (and the spectrum)
/// need the record complete: when it ends before `expected_samples` (divergence) they are
/// nullopt, the per-period ones are those of its complete periods.
class MetricsAccumulator {
 public:
  /// psd_segment_samples: -1 no spectrum; 0 or more, the Welch segment (as welch_psd()).
  MetricsAccumulator(const RecordGeometry& g, std::int64_t expected_samples,
                     std::vector<double> harmonics_hz, std::int64_t psd_segment_samples = -1);
  /// The next samples, in order (e and u of equal length).
  void add(std::span<const double> e_um, std::span<const double> u_a);
  [[nodiscard]] std::int64_t samples() const noexcept { return n_; }
  [[nodiscard]] ControllerMetrics finish() const;
  /// The Welch PSD of the error over the last averaging-window length of the record, when asked
  /// for, the record is complete and that length is at least 2 samples; else nullopt.
  [[nodiscard]] std::optional<Psd> psd() const;
  /// Samples (and per-phase sums) held: bounded by the windows, not the record's length.
  [[nodiscard]] std::size_t held_values() const noexcept;

 private:
  RecordGeometry g_;
  std::vector<double> harmonics_hz_;
  std::int64_t expected_ = 0;
  std::int64_t n_ = 0;
  SampleRange steady_, avg_, psd_range_;
  std::int64_t origin_ = 0;  // the index origin of the harmonics' phase (see metrics.cpp)
  std::vector<double> e_steady_, u_steady_;
  std::vector<double> rpe_sum_, phase_mean_, phase_m2_;
  std::int64_t avg_windows_ = 0;
  std::optional<WelchAccumulator> welch_;
  std::int64_t period_ = 0;
  std::int64_t period_end_ = 0;
  double period_sum_sq_ = 0, period_min_ = 0, period_max_ = 0;
  double u_peak_ = 0;
  std::vector<double> period_rms_, period_p2p_;
};

/// Fills periods_to_10pct / periods_to_1pct against the baseline's steady RMS.
void set_periods_to_fraction(ControllerMetrics& m, double baseline_steady_rms_um);

}  // namespace smlc::analysis
