#include "smlc/analysis/metrics.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "smlc/kernel/phase_clock.hpp"

namespace smlc::analysis {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string full(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

void check_range(std::span<const double> x, SampleRange r) {
  if (r.begin < 0 || r.end < r.begin || r.end > static_cast<std::int64_t>(x.size())) {
    throw std::invalid_argument("sample range [" + std::to_string(r.begin) + ", " +
                                std::to_string(r.end) + ") lies outside the record of " +
                                std::to_string(x.size()) + " samples");
  }
}

// (a b) mod m without overflow, for a, b < m < 2^63.
std::uint64_t mul_mod(std::uint64_t a, std::uint64_t b, std::uint64_t m) {
  std::uint64_t result = 0;
  while (b > 0) {
    if (b & 1u) {
      result += a;
      if (result >= m) result -= m;
    }
    a += a;
    if (a >= m) a -= m;
    b >>= 1u;
  }
  return result;
}

}  // namespace

RecordGeometry record_geometry(double sample_rate_hz, double period_s) {
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz)) {
    throw std::invalid_argument("sample_rate_hz = " + full(sample_rate_hz) +
                                ": must be positive and finite, Hz");
  }
  if (!(period_s > 0) || !std::isfinite(period_s)) {
    throw std::invalid_argument("period_s = " + full(period_s) +
                                ": must be positive and finite, s");
  }
  const double ratio = sample_rate_hz * period_s;
  if (!(ratio >= 2)) {
    throw std::invalid_argument("period_s = " + full(period_s) +
                                ": must span at least 2 samples (" + full(ratio) + " at " +
                                full(sample_rate_hz) + " Hz)");
  }
  RecordGeometry g;
  g.sample_rate_hz = sample_rate_hz;
  g.period_s = period_s;
  // The same rational detection as the controller's phase clock: one notion of "exact".
  const Rational r = find_small_rational(ratio, 1000, 1e-9);
  if (r.den != 0) {
    g.window_samples = r.num;
    g.window_periods = r.den;
    g.repeat_window_exact = true;
  } else {
    g.window_samples = static_cast<std::int64_t>(std::llround(3.0 * ratio));
    g.window_periods = 3;
    g.repeat_window_exact = false;
  }
  return g;
}

std::int64_t period_start(const RecordGeometry& g, std::int64_t j) {
  if (g.repeat_window_exact) {
    // ceil(j P / Q) in integers.
    return (j * g.window_samples + g.window_periods - 1) / g.window_periods;
  }
  return static_cast<std::int64_t>(
      std::ceil(static_cast<double>(j) * g.sample_rate_hz * g.period_s));
}

std::int64_t complete_periods(const RecordGeometry& g, std::int64_t n) {
  if (n <= 0) return 0;
  std::int64_t j = g.repeat_window_exact
                       ? n * g.window_periods / g.window_samples
                       : static_cast<std::int64_t>(
                             std::floor(static_cast<double>(n) / (g.sample_rate_hz * g.period_s)));
  while (j > 0 && period_start(g, j) > n) --j;
  while (period_start(g, j + 1) <= n) ++j;
  return j;
}

SampleRange steady_window(const RecordGeometry& g, std::int64_t n) {
  const std::int64_t w = g.window_samples;
  const std::int64_t available = n / w;
  if (available == 0) return {0, 0};
  const std::int64_t wanted = (3 + g.window_periods - 1) / g.window_periods;
  const std::int64_t m = std::min(wanted, available);
  return {(available - m) * w, available * w};
}

SampleRange averaging_window(const RecordGeometry& g, std::int64_t n) {
  const std::int64_t w = g.window_samples;
  const std::int64_t available = n / w;
  if (available == 0) return {0, 0};
  const std::int64_t m = std::max(available / 2, std::min<std::int64_t>(2, available));
  return {(available - m) * w, available * w};
}

double rms(std::span<const double> x, SampleRange r) {
  check_range(x, r);
  if (r.size() == 0) return kNaN;
  double sum = 0;
  for (std::int64_t k = r.begin; k < r.end; ++k) sum += x[k] * x[k];
  return std::sqrt(sum / static_cast<double>(r.size()));
}

double peak_to_peak(std::span<const double> x, SampleRange r) {
  check_range(x, r);
  if (r.size() == 0) return kNaN;
  const auto [lo, hi] = std::minmax_element(x.begin() + r.begin, x.begin() + r.end);
  return *hi - *lo;
}

double peak_abs(std::span<const double> x, SampleRange r) {
  check_range(x, r);
  if (r.size() == 0) return kNaN;
  double m = 0;
  for (std::int64_t k = r.begin; k < r.end; ++k) m = std::max(m, std::abs(x[k]));
  return m;
}

namespace {

// cos and sin of 2 pi r / p for r in [0, p): the values the exact-window projection below
// would compute per sample (the same expression, so the same bits), computed once per thread
// and repeat window and shared by every harmonic, controller and run that has that window.
// Windows longer than kMaxTabulated samples compute per sample instead (the table's memory).
struct PhaseTable {
  static constexpr std::uint64_t kMaxTabulated = std::uint64_t{1} << 18;  // 4 MiB of table
  std::uint64_t p = 0;
  std::vector<double> cos_sin;  // cos, sin of residue r at 2r, 2r + 1
};

double phase_angle(std::uint64_t residue, double inv_p) {
  return 2.0 * std::numbers::pi * static_cast<double>(residue) * inv_p;
}

const PhaseTable* phase_table(std::uint64_t p) {
  if (p > PhaseTable::kMaxTabulated) return nullptr;
  thread_local PhaseTable t;
  if (t.p != p) {
    t.p = 0;
    t.cos_sin.resize(2 * p);
    const double inv_p = 1.0 / static_cast<double>(p);
    for (std::uint64_t r = 0; r < p; ++r) {
      const double angle = phase_angle(r, inv_p);
      t.cos_sin[2 * r] = std::cos(angle);
      t.cos_sin[2 * r + 1] = std::sin(angle);
    }
    t.p = p;
  }
  return &t;
}

// The projection of harmonic_amplitude() on the samples x[k], k in [r.begin, r.end), held at
// data[k - r.begin]: the phase of sample k is that of its index k (so a window held apart from
// its record keeps the arithmetic of the record it came from).
double harmonic_amplitude_at(const double* data, SampleRange r, const RecordGeometry& g,
                             double frequency_hz) {
  if (r.size() == 0) return kNaN;
  const auto x = [&](std::int64_t k) { return data[k - r.begin]; };
  const double len = static_cast<double>(r.size());
  if (frequency_hz == 0) {
    double sum = 0;
    for (std::int64_t k = r.begin; k < r.end; ++k) sum += x(k);
    return std::abs(sum / len);
  }
  const double order = frequency_hz * g.period_s;
  const double rounded = std::round(order);
  double re = 0, im = 0;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  if (g.repeat_window_exact && rounded >= 1 && std::abs(order - rounded) <= 1e-9 * rounded) {
    // Sample k is at h k Q / P cycles: keep the residue (h k Q) mod P in integers.
    const auto p = static_cast<std::uint64_t>(g.window_samples);
    const std::uint64_t step = mul_mod(static_cast<std::uint64_t>(rounded) % p,
                                       static_cast<std::uint64_t>(g.window_periods) % p, p);
    std::uint64_t residue = mul_mod(static_cast<std::uint64_t>(r.begin) % p, step, p);
    const double inv_p = 1.0 / static_cast<double>(g.window_samples);
    if (const PhaseTable* t = phase_table(p)) {
      const double* cs = t->cos_sin.data();
      for (std::int64_t k = r.begin; k < r.end; ++k) {
        re += x(k) * cs[2 * residue];
        im += x(k) * cs[2 * residue + 1];
        residue += step;
        if (residue >= p) residue -= p;
      }
    } else {
      for (std::int64_t k = r.begin; k < r.end; ++k) {
        const double angle = phase_angle(residue, inv_p);
        re += x(k) * std::cos(angle);
        im += x(k) * std::sin(angle);
        residue += step;
        if (residue >= p) residue -= p;
      }
    }
  } else {
    const double w = kTwoPi * frequency_hz / g.sample_rate_hz;
    for (std::int64_t k = r.begin; k < r.end; ++k) {
      const double angle = w * static_cast<double>(k);
      re += x(k) * std::cos(angle);
      im += x(k) * std::sin(angle);
    }
  }
  return 2.0 / len * std::hypot(re, im);
}

}  // namespace

double harmonic_amplitude(std::span<const double> x, SampleRange r, const RecordGeometry& g,
                          double frequency_hz) {
  check_range(x, r);
  return harmonic_amplitude_at(x.data() + r.begin, r, g, frequency_hz);
}

RepeatableSplit repeatable_split(std::span<const double> x, SampleRange r,
                                 const RecordGeometry& g) {
  check_range(x, r);
  const std::int64_t w = g.window_samples;
  if (r.size() < w || r.size() % w != 0) {
    throw std::invalid_argument("synchronous averaging needs a whole number of repeat windows of " +
                                std::to_string(w) + " samples, got " + std::to_string(r.size()));
  }
  const std::int64_t m = r.size() / w;
  std::vector<double> rpe(static_cast<std::size_t>(w), 0.0);
  for (std::int64_t i = 0; i < m; ++i) {
    for (std::int64_t p = 0; p < w; ++p) rpe[p] += x[r.begin + i * w + p];
  }
  for (auto& v : rpe) v /= static_cast<double>(m);
  double sq = 0;
  for (std::int64_t i = 0; i < m; ++i) {
    for (std::int64_t p = 0; p < w; ++p) {
      const double d = x[r.begin + i * w + p] - rpe[p];
      sq += d * d;
    }
  }
  RepeatableSplit out;
  const auto [lo, hi] = std::minmax_element(rpe.begin(), rpe.end());
  out.rpe_peak_to_peak = *hi - *lo;
  out.nrpe_3sigma = 3.0 * std::sqrt(sq / static_cast<double>(r.size()));
  out.windows = m;
  return out;
}

RepeatableAccumulator::RepeatableAccumulator(std::int64_t sectors, std::int64_t discard_samples)
    : sectors_(sectors), discard_(discard_samples) {
  if (sectors < 1) {
    throw std::invalid_argument("repeatable metrics: sectors = " + std::to_string(sectors) +
                                ": must be >= 1 (samples per revolution)");
  }
  if (discard_samples < 0) {
    throw std::invalid_argument("repeatable metrics: discard_samples = " +
                                std::to_string(discard_samples) + ": must be >= 0");
  }
  const auto n = static_cast<std::size_t>(sectors);
  current_.assign(n, 0.0);
  mean_.assign(n, 0.0);
  m2_.assign(n, 0.0);
}

void RepeatableAccumulator::add(std::span<const double> pes) {
  std::size_t i = 0;
  if (seen_ < discard_) {
    const auto skip = static_cast<std::size_t>(
        std::min<std::int64_t>(discard_ - seen_, static_cast<std::int64_t>(pes.size())));
    seen_ += static_cast<std::int64_t>(skip);
    i = skip;
  }
  for (; i < pes.size(); ++i, ++seen_) {
    current_[static_cast<std::size_t>(filled_)] = pes[i];
    if (++filled_ < sectors_) continue;
    // A whole revolution: Welford's update of every sector's mean and squared deviations.
    ++revolutions_;
    const double r = static_cast<double>(revolutions_);
    for (std::size_t j = 0; j < current_.size(); ++j) {
      const double d = current_[j] - mean_[j];
      mean_[j] += d / r;
      m2_[j] += d * (current_[j] - mean_[j]);
    }
    filled_ = 0;
  }
}

std::optional<RepeatableMetrics> RepeatableAccumulator::finish() const {
  if (revolutions_ < 2) return std::nullopt;
  RepeatableMetrics m;
  m.sectors = sectors_;
  m.discard_samples = discard_;
  m.revolutions = revolutions_;
  m.rpe = mean_;
  const auto [lo, hi] = std::minmax_element(mean_.begin(), mean_.end());
  m.rpe_pp = *hi - *lo;
  const double r = static_cast<double>(revolutions_);
  const double s = static_cast<double>(sectors_);
  double sum_m2 = 0, grand = 0;
  for (std::size_t j = 0; j < mean_.size(); ++j) {
    sum_m2 += m2_[j];
    grand += mean_[j];
  }
  grand /= s;
  m.nrpe_3sigma = 3.0 * std::sqrt(sum_m2 / (r - 1.0) / s);
  // Total squared deviation = within sectors + between sectors (exact decomposition).
  double between = 0;
  for (double v : mean_) between += (v - grand) * (v - grand);
  m.pes_3sigma = 3.0 * std::sqrt((sum_m2 + r * between) / (r * s - 1.0));
  return m;
}

double rpe_harmonic_amplitude(const RepeatableMetrics& m, std::int64_t cycles) {
  const auto n = static_cast<std::int64_t>(m.rpe.size());
  if (cycles < 0 || 2 * cycles > n) {
    throw std::invalid_argument("rpe_harmonic_amplitude: cycles = " + std::to_string(cycles) +
                                ": must be 0 .. sectors/2 = " + std::to_string(n / 2));
  }
  // The angle reduced in integers ((cycles j) mod n): no precision lost on long revolutions.
  std::complex<double> sum = 0;
  for (std::int64_t j = 0; j < n; ++j) {
    const double a =
        2.0 * std::numbers::pi * static_cast<double>((cycles * j) % n) / static_cast<double>(n);
    sum += m.rpe[static_cast<std::size_t>(j)] * std::polar(1.0, -a);
  }
  const double scale = cycles == 0 || 2 * cycles == n ? 1.0 : 2.0;
  return scale * std::abs(sum) / static_cast<double>(n);
}

std::optional<RepeatableMetrics> repeatable_metrics(std::span<const double> pes,
                                                    std::int64_t sectors,
                                                    std::int64_t discard_samples) {
  RepeatableAccumulator acc(sectors, discard_samples);
  acc.add(pes);
  return acc.finish();
}

struct WelchAccumulator::Fft {
  Eigen::FFT<double> fft;
  std::vector<double> seg;
  std::vector<std::complex<double>> spec;
};

WelchAccumulator::WelchAccumulator(std::int64_t n, double sample_rate_hz,
                                   std::int64_t segment_samples)
    : n_(n), sample_rate_hz_(sample_rate_hz), fft_(std::make_unique<Fft>()) {
  if (n < 2) {
    throw std::invalid_argument("welch_psd: needs at least 2 samples, got " + std::to_string(n));
  }
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz)) {
    throw std::invalid_argument("welch_psd: sample_rate_hz = " + full(sample_rate_hz) +
                                ": must be positive and finite, Hz");
  }
  if (segment_samples < 0) {
    throw std::invalid_argument("welch_psd: segment_samples = " + std::to_string(segment_samples) +
                                ": must be >= 0 (0 = automatic)");
  }
  len_ = segment_samples == 0 ? 256 : segment_samples;
  len_ = std::min(len_, n);
  step_ = len_ - len_ / 2;  // 50 % overlap (noverlap = floor(len/2))
  segments_ = (n - len_) / step_ + 1;
  window_.resize(static_cast<std::size_t>(len_));
  for (std::int64_t i = 0; i < len_; ++i) {
    // Periodic Hann, as scipy.signal.get_window("hann", len).
    window_[i] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * static_cast<double>(i) /
                                      static_cast<double>(len_));
    wsum2_ += window_[i] * window_[i];
  }
  acc_.assign(static_cast<std::size_t>(len_ / 2 + 1), 0.0);
  buffer_.reserve(static_cast<std::size_t>(len_));
  fft_->seg.resize(static_cast<std::size_t>(len_));
}

WelchAccumulator::WelchAccumulator(WelchAccumulator&&) noexcept = default;
WelchAccumulator& WelchAccumulator::operator=(WelchAccumulator&&) noexcept = default;
WelchAccumulator::~WelchAccumulator() = default;

void WelchAccumulator::add(std::span<const double> x) {
  for (const double v : x) {
    if (done_ == segments_ || seen_ >= n_) return;
    buffer_.push_back(v);
    ++seen_;
    if (static_cast<std::int64_t>(buffer_.size()) == len_) {
      transform();
      buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(step_));
    }
  }
}

void WelchAccumulator::transform() {
  double mean = 0;
  for (std::int64_t i = 0; i < len_; ++i) mean += buffer_[i];
  mean /= static_cast<double>(len_);
  std::vector<double>& seg = fft_->seg;
  for (std::int64_t i = 0; i < len_; ++i) seg[i] = (buffer_[i] - mean) * window_[i];
  fft_->fft.fwd(fft_->spec, seg);
  const auto bins = static_cast<std::int64_t>(acc_.size());
  for (std::int64_t b = 0; b < bins; ++b) acc_[b] += std::norm(fft_->spec[b]);
  ++done_;
}

Psd WelchAccumulator::finish() const {
  if (done_ < segments_) {
    throw std::logic_error("welch_psd: " + std::to_string(seen_) + " of " + std::to_string(n_) +
                           " samples given");
  }
  const auto bins = static_cast<std::int64_t>(acc_.size());
  Psd out;
  out.segment_samples = len_;
  out.frequency_hz.resize(static_cast<std::size_t>(bins));
  out.density.resize(static_cast<std::size_t>(bins));
  const double scale = 1.0 / (sample_rate_hz_ * wsum2_ * static_cast<double>(segments_));
  for (std::int64_t b = 0; b < bins; ++b) {
    const bool edge = b == 0 || (len_ % 2 == 0 && b == len_ / 2);
    out.frequency_hz[b] = static_cast<double>(b) * sample_rate_hz_ / static_cast<double>(len_);
    out.density[b] = acc_[b] * scale * (edge ? 1.0 : 2.0);
  }
  return out;
}

Psd welch_psd(std::span<const double> x, double sample_rate_hz, std::int64_t segment_samples) {
  WelchAccumulator w(static_cast<std::int64_t>(x.size()), sample_rate_hz, segment_samples);
  w.add(x);
  return w.finish();
}

std::int64_t default_segment_samples(const RecordGeometry& g) {
  const double want = 4.0 * g.sample_rate_hz * g.period_s;
  std::int64_t len = 2;
  while (static_cast<double>(len) < want) len *= 2;
  return len;
}

std::string frequency_key(double frequency_hz) {
  if (frequency_hz == 0) return "0";
  char buf[400];
  const auto res = std::to_chars(buf, buf + sizeof buf, frequency_hz, std::chars_format::fixed);
  return std::string(buf, res.ptr);
}

std::optional<int> periods_below(std::span<const double> period_rms, double threshold) {
  if (period_rms.empty()) return std::nullopt;
  for (std::size_t i = period_rms.size(); i-- > 0;) {
    if (!(period_rms[i] < threshold)) {
      if (i + 1 == period_rms.size()) return std::nullopt;
      return static_cast<int>(i + 2);
    }
  }
  return 1;
}

MetricsAccumulator::MetricsAccumulator(const RecordGeometry& g, std::int64_t expected_samples,
                                       std::vector<double> harmonics_hz,
                                       std::int64_t psd_segment_samples)
    : g_(g), harmonics_hz_(std::move(harmonics_hz)), expected_(expected_samples) {
  steady_ = steady_window(g, expected_samples);
  avg_ = averaging_window(g, expected_samples);
  // The harmonics' phases count samples from where the windows' samples were once kept from
  // (the earlier of the two windows): the same arithmetic as before the windows were held apart.
  const std::int64_t kept_from = std::min(steady_.size() > 0 ? steady_.begin : expected_samples,
                                          avg_.size() > 0 ? avg_.begin : expected_samples);
  origin_ = steady_.begin - kept_from;
  e_steady_.reserve(static_cast<std::size_t>(steady_.size()));
  u_steady_.reserve(static_cast<std::size_t>(steady_.size()));
  if (avg_.size() > 0) {
    const auto w = static_cast<std::size_t>(g.window_samples);
    rpe_sum_.assign(w, 0.0);
    phase_mean_.assign(w, 0.0);
    phase_m2_.assign(w, 0.0);
  }
  if (psd_segment_samples >= 0 && avg_.size() >= 2) {
    psd_range_ = {expected_samples - avg_.size(), expected_samples};
    welch_.emplace(psd_range_.size(), g.sample_rate_hz, psd_segment_samples);
  }
  period_end_ = period_start(g, 1);
}

void MetricsAccumulator::add(std::span<const double> e_um, std::span<const double> u_a) {
  if (e_um.size() != u_a.size()) {
    throw std::invalid_argument("metrics: e has " + std::to_string(e_um.size()) +
                                " samples but u has " + std::to_string(u_a.size()));
  }
  // Each statistic runs over its own stretch of the block, sample by sample in order: the same
  // operations on the same values as one pass over every statistic per sample, so the same
  // bits, without a period boundary's integer division or a window test per sample.
  const std::int64_t first = n_;
  const auto len = static_cast<std::int64_t>(e_um.size());
  const std::int64_t last = first + len;
  const double* e = e_um.data();
  const double* u = u_a.data();
  // Per period: RMS and peak-to-peak, a period at a time.
  for (std::int64_t k = first; k < last;) {
    if (k == period_start(g_, period_)) {
      period_sum_sq_ = 0;
      period_min_ = e[k - first];
      period_max_ = e[k - first];
    }
    // To the period's end, or the block's (a period that never ends runs to the block's).
    const std::int64_t to = period_end_ > k ? std::min(last, period_end_) : last;
    double sum_sq = period_sum_sq_, lo = period_min_, hi = period_max_;
    for (std::int64_t j = k; j < to; ++j) {
      const double x = e[j - first];
      sum_sq += x * x;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    period_sum_sq_ = sum_sq;
    period_min_ = lo;
    period_max_ = hi;
    k = to;
    if (k == period_end_) {
      const double plen = static_cast<double>(period_end_ - period_start(g_, period_));
      period_rms_.push_back(std::sqrt(period_sum_sq_ / plen));
      period_p2p_.push_back(period_max_ - period_min_);
      ++period_;
      period_end_ = period_start(g_, period_ + 1);
    }
  }
  double peak = u_peak_;
  for (std::int64_t j = 0; j < len; ++j) peak = std::max(peak, std::abs(u[j]));
  u_peak_ = peak;
  // The steady window's samples, held.
  if (const std::int64_t from = std::max(first, steady_.begin), to = std::min(last, steady_.end);
      from < to) {
    e_steady_.insert(e_steady_.end(), e + (from - first), e + (to - first));
    u_steady_.insert(u_steady_.end(), u + (from - first), u + (to - first));
  }
  // Synchronous averaging: the per-phase sum (the RPE, summed window by window as the two-pass
  // repeatable_split() does) and Welford's running mean and M2 per phase (the NRPE's variance
  // without a second pass over the samples).
  if (const std::int64_t from = std::max(first, avg_.begin), to = std::min(last, avg_.end);
      from < to) {
    const std::int64_t w = g_.window_samples;
    const std::int64_t off = from - avg_.begin;
    auto p = static_cast<std::size_t>(off % w);
    std::int64_t windows_before = off / w;  // whole windows before this sample
    double count = static_cast<double>(windows_before + 1);
    for (std::int64_t j = from; j < to; ++j) {
      const double x = e[j - first];
      rpe_sum_[p] += x;
      const double delta = x - phase_mean_[p];
      phase_mean_[p] += delta / count;
      phase_m2_[p] += delta * (x - phase_mean_[p]);
      if (++p == rpe_sum_.size()) {
        ++avg_windows_;
        p = 0;
        count = static_cast<double>(++windows_before + 1);
      }
    }
  }
  n_ = last;
  if (welch_) {
    // The part of this block inside the spectrum's range, in order.
    const std::int64_t from = std::max(first, psd_range_.begin);
    const std::int64_t to = std::min(n_, psd_range_.end);
    if (from < to) {
      welch_->add(e_um.subspan(static_cast<std::size_t>(from - first),
                               static_cast<std::size_t>(to - from)));
    }
  }
}

ControllerMetrics MetricsAccumulator::finish() const {
  ControllerMetrics m;
  m.period_rms_um = period_rms_;
  m.period_peak_to_peak_um = period_p2p_;
  if (n_ > 0) m.u_peak_a = u_peak_;
  // The window metrics need the record complete (a shorter one's windows were not held).
  if (n_ != expected_) return m;
  if (steady_.size() > 0) {
    const SampleRange all{0, steady_.size()};
    m.steady_begin = steady_.begin;
    m.steady_end = steady_.end;
    m.steady_rms_um = rms(e_steady_, all);
    m.peak_to_peak_um = peak_to_peak(e_steady_, all);
    m.u_rms_a = rms(u_steady_, all);
    double mean = 0;
    for (const double e : e_steady_) mean += e;
    mean /= static_cast<double>(steady_.size());
    double var = 0;
    for (const double e : e_steady_) var += (e - mean) * (e - mean);
    m.three_sigma_um = 3.0 * std::sqrt(var / static_cast<double>(steady_.size()));
    const SampleRange at{origin_, origin_ + steady_.size()};
    m.harmonics_um[0.0] = harmonic_amplitude_at(e_steady_.data(), at, g_, 0.0);
    for (double f : harmonics_hz_) {
      m.harmonics_um[f] = harmonic_amplitude_at(e_steady_.data(), at, g_, f);
    }
  }
  if (avg_.size() > 0) {
    const double windows = static_cast<double>(avg_windows_);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, sq = 0;
    for (std::size_t p = 0; p < rpe_sum_.size(); ++p) {
      const double rpe = rpe_sum_[p] / windows;
      lo = std::min(lo, rpe);
      hi = std::max(hi, rpe);
      sq += phase_m2_[p];
    }
    m.rpe_peak_to_peak_um = hi - lo;
    m.nrpe_3sigma_um = 3.0 * std::sqrt(sq / static_cast<double>(avg_.size()));
  }
  return m;
}

std::optional<Psd> MetricsAccumulator::psd() const {
  if (!welch_ || n_ != expected_) return std::nullopt;
  return welch_->finish();
}

std::size_t MetricsAccumulator::held_values() const noexcept {
  return e_steady_.capacity() + u_steady_.capacity() + rpe_sum_.size() + phase_mean_.size() +
         phase_m2_.size() + (welch_ ? welch_->held_samples() : 0) + period_rms_.size() +
         period_p2p_.size();
}

ControllerMetrics compute_metrics(std::span<const double> e_um, std::span<const double> u_a,
                                  const RecordGeometry& g, std::span<const double> harmonics_hz) {
  MetricsAccumulator acc(g, static_cast<std::int64_t>(e_um.size()),
                         std::vector<double>(harmonics_hz.begin(), harmonics_hz.end()));
  acc.add(e_um, u_a);
  return acc.finish();
}

void set_periods_to_fraction(ControllerMetrics& m, double baseline_steady_rms_um) {
  if (!std::isfinite(baseline_steady_rms_um)) {
    m.periods_to_10pct.reset();
    m.periods_to_1pct.reset();
    return;
  }
  m.periods_to_10pct = periods_below(m.period_rms_um, 0.1 * baseline_steady_rms_um);
  m.periods_to_1pct = periods_below(m.period_rms_um, 0.01 * baseline_steady_rms_um);
}

}  // namespace smlc::analysis
