#include "smlc/disturbance/disturbance.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>

#include "smlc/kernel/phase_clock.hpp"
#include "smlc/lti/lti.hpp"

namespace smlc {
namespace {

__extension__ typedef unsigned __int128 U128;

// Shortest text that reads back to the same double (full precision in messages).
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Tables above this many samples are not built (memory); the component runs in fixed point.
constexpr std::uint64_t kMaxTableSamples = std::uint64_t{1} << 20;

double fraction_of(std::uint64_t phase_u64) noexcept {
  return static_cast<double>(phase_u64 >> 11) * 0x1.0p-53;
}

// Periodic linear interpolation of one period of samples at phase fraction f in [0, 1).
double interpolate(const std::vector<double>& samples, double fraction) noexcept {
  const double pos = fraction * static_cast<double>(samples.size());
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  const std::size_t i0 = i % samples.size();
  const std::size_t i1 = (i0 + 1) % samples.size();
  return samples[i0] + f * (samples[i1] - samples[i0]);
}

int max_order(const CompositeSinusoid& s) {
  int m = 0;
  for (const auto& h : s.harmonics) m = std::max(m, h.order);
  return m;
}

}  // namespace

CompositeSinusoid eq23_disturbance(double f0_hz, double scale) {
  CompositeSinusoid s;
  s.f0_hz = f0_hz;
  s.bias = 0.1 * scale;
  s.harmonics = {{1, scale, 0.0}, {2, 0.5 * scale, 0.0}, {4, 0.25 * scale, 0.0}};
  return s;
}

std::vector<std::string> find_signal_problems(const SignalSpec& spec, double fs,
                                              const std::string& prefix) {
  std::vector<std::string> out;
  const double nyquist = 0.5 * fs;
  for (std::size_t i = 0; i < spec.sinusoids.size(); ++i) {
    const auto& s = spec.sinusoids[i];
    const std::string p = prefix + ".sinusoids[" + std::to_string(i) + "]";
    const int mo = std::max(1, max_order(s));
    if (!(std::isfinite(s.f0_hz) && s.f0_hz > 0)) {
      out.push_back(p + ".f0_hz = " + num(s.f0_hz) + ": must be positive and finite (Hz)");
    } else if (!(s.f0_hz * mo < nyquist)) {
      out.push_back(p + ".f0_hz = " + num(s.f0_hz) + ": harmonic " + std::to_string(mo) + " at " +
                    num(s.f0_hz * mo) + " Hz must lie below Nyquist fs/2 = " + num(nyquist) +
                    " Hz");
    }
    if (!std::isfinite(s.bias)) out.push_back(p + ".bias = " + num(s.bias) + ": must be finite");
    for (std::size_t j = 0; j < s.harmonics.size(); ++j) {
      const auto& h = s.harmonics[j];
      const std::string q = p + ".harmonics[" + std::to_string(j) + "]";
      if (h.order < 1) {
        out.push_back(q + ".order = " + std::to_string(h.order) + ": must be an integer >= 1");
      }
      if (!std::isfinite(h.amplitude)) {
        out.push_back(q + ".amplitude = " + num(h.amplitude) + ": must be finite");
      }
      if (!std::isfinite(h.phase_rad)) {
        out.push_back(q + ".phase_rad = " + num(h.phase_rad) + ": must be finite (rad)");
      }
    }
  }
  for (std::size_t i = 0; i < spec.runouts.size(); ++i) {
    const auto& r = spec.runouts[i];
    const std::string p = prefix + ".runouts[" + std::to_string(i) + "]";
    if (!(std::isfinite(r.f0_hz) && r.f0_hz > 0 && r.f0_hz < nyquist)) {
      out.push_back(p + ".f0_hz = " + num(r.f0_hz) +
                    ": must be positive, finite and below Nyquist fs/2 = " + num(nyquist) + " Hz");
    }
    if (r.samples.size() < 2) {
      out.push_back(p + ".samples: " + std::to_string(r.samples.size()) +
                    " given: at least 2 samples of one period are needed");
    }
    for (std::size_t j = 0; j < r.samples.size(); ++j) {
      if (!std::isfinite(r.samples[j])) {
        out.push_back(p + ".samples[" + std::to_string(j) + "] = " + num(r.samples[j]) +
                      ": must be finite");
      }
    }
  }
  for (std::size_t i = 0; i < spec.sector_tables.size(); ++i) {
    const auto& t = spec.sector_tables[i];
    const std::string p = prefix + ".sector_tables[" + std::to_string(i) + "]";
    if (t.values.empty()) out.push_back(p + ".values: empty: at least 1 value is needed");
    for (std::size_t j = 0; j < t.values.size(); ++j) {
      if (!std::isfinite(t.values[j])) {
        out.push_back(p + ".values[" + std::to_string(j) + "] = " + num(t.values[j]) +
                      ": must be finite");
      }
    }
  }
  for (std::size_t i = 0; i < spec.shaped.size(); ++i) {
    for (std::size_t j = 0; j < spec.shaped[i].filters.size(); ++j) {
      const Resonance& r = spec.shaped[i].filters[j];
      const std::string p =
          prefix + ".shaped[" + std::to_string(i) + "].filters[" + std::to_string(j) + "]";
      if (!(std::isfinite(r.frequency_hz) && r.frequency_hz > 0 && r.frequency_hz < nyquist)) {
        out.push_back(p + ".frequency_hz = " + num(r.frequency_hz) +
                      ": must be positive and below Nyquist fs/2 = " + num(nyquist) + " Hz");
      }
      if (!(std::isfinite(r.damping) && r.damping > 0 && r.damping < 1)) {
        out.push_back(p + ".damping = " + num(r.damping) + ": must be in (0, 1)");
      }
      if (!(std::isfinite(r.gain) && r.gain >= 0)) {
        out.push_back(p + ".gain = " + num(r.gain) + ": must be finite and >= 0");
      }
    }
  }
  for (std::size_t i = 0; i < spec.noises.size(); ++i) {
    const auto& n = spec.noises[i];
    if (!(std::isfinite(n.std_dev) && n.std_dev >= 0)) {
      out.push_back(prefix + ".noises[" + std::to_string(i) + "].std_dev = " + num(n.std_dev) +
                    ": must be finite and >= 0");
    }
  }
  return out;
}

std::uint64_t SignalGenerator::increment(double f0_hz, double dt) noexcept {
  const long double ratio = static_cast<long double>(f0_hz) * static_cast<long double>(dt);
  const long double frac = ratio - std::floor(ratio);
  const long double scaled = frac * 0x1.0p64L + 0.5L;
  return scaled < 0x1.0p64L ? static_cast<std::uint64_t>(scaled) : 0;
}

SignalGenerator::SignalGenerator(const SignalSpec& spec, double fs, std::uint64_t seed,
                                 const std::string& name) {
  if (!(std::isfinite(fs) && fs > 0)) {
    throw std::invalid_argument(name + ": sample_rate_hz = " + num(fs) +
                                ": must be positive and finite (Hz)");
  }
  const auto problems = find_signal_problems(spec, fs, name);
  if (!problems.empty()) {
    std::string msg;
    for (const auto& p : problems) msg += (msg.empty() ? "" : "\n") + p;
    throw std::invalid_argument(msg);
  }
  fs_ = fs;
  dt_ = 1.0 / fs;
  auto setup = [&](Periodic& c) {
    c.inc = increment(c.f0_hz, dt_);
    const Rational r = find_small_rational(fs / c.f0_hz, 1000);
    if (r.den != 0 && static_cast<std::uint64_t>(r.num) <= kMaxTableSamples) {
      c.tabulated = true;
      c.p = static_cast<std::uint64_t>(r.num);
      c.q = static_cast<std::uint64_t>(r.den) % c.p;
      c.table.resize(c.p);
      for (std::uint64_t i = 0; i < c.p; ++i) c.table[i] = waveform_rational(c, i);
    }
    periodic_.push_back(std::move(c));
  };
  for (const auto& s : spec.sinusoids) {
    Periodic c;
    c.bias = s.bias;
    c.harmonics = s.harmonics;
    c.f0_hz = s.f0_hz;
    setup(c);
  }
  for (const auto& t : spec.runouts) {
    Periodic c;
    c.is_table_waveform = true;
    c.samples = t.samples;
    c.f0_hz = t.f0_hz;
    setup(c);
  }
  for (const auto& t : spec.sector_tables) tables_.push_back({t.values, 0});
  for (const auto& sh : spec.shaped) {
    for (const Resonance& r : sh.filters) {
      const ResonatorMatrices m = discretize_resonance(r, dt_);
      Resonator z;
      for (int i = 0; i < 2; ++i) {
        for (int j = 0; j < 2; ++j) z.phi[i][j] = m.phi[i][j];
        z.g[i] = m.gamma[i] * r.gain;
        z.c[i] = m.c[i];
      }
      z.stream_id = r.stream_id;
      z.normal.seed(derive_seed(seed, r.stream_id));
      resonators_.push_back(z);
    }
  }
  for (const auto& n : spec.noises) {
    Noise z;
    z.std_dev = n.std_dev;
    z.stream_id = n.stream_id;
    z.normal.seed(derive_seed(seed, n.stream_id));
    noise_.push_back(z);
  }
}

SignalGenerator SignalGenerator::with_seed(std::uint64_t seed) const {
  SignalGenerator g = *this;
  for (Resonator& z : g.resonators_) z.normal.seed(derive_seed(seed, z.stream_id));
  for (Noise& z : g.noise_) z.normal.seed(derive_seed(seed, z.stream_id));
  return g;
}

double SignalGenerator::waveform_rational(const Periodic& c, std::uint64_t r) noexcept {
  if (c.is_table_waveform) {
    return interpolate(c.samples, static_cast<double>(r) / static_cast<double>(c.p));
  }
  double v = c.bias;
  for (const auto& h : c.harmonics) {
    const std::uint64_t m = static_cast<std::uint64_t>(h.order) % c.p * r % c.p;
    const double frac = static_cast<double>(m) / static_cast<double>(c.p);
    v += h.amplitude * std::sin(kTwoPi * frac + h.phase_rad);
  }
  return v;
}

double SignalGenerator::waveform(const Periodic& c, std::uint64_t phase) noexcept {
  if (c.is_table_waveform) return interpolate(c.samples, fraction_of(phase));
  double v = c.bias;
  for (const auto& h : c.harmonics) {
    const std::uint64_t ph = static_cast<std::uint64_t>(h.order) * phase;  // mod 2^64: exact
    v += h.amplitude * std::sin(kTwoPi * fraction_of(ph) + h.phase_rad);
  }
  return v;
}

void SignalGenerator::fill(std::span<double> out) noexcept {
  for (double& v : out) v = 0.0;
  for (auto& c : periodic_) {
    if (c.tabulated) {
      const double* tab = c.table.data();
      std::uint64_t r = c.residue;
      const std::uint64_t p = c.p, q = c.q;
      const double sc = c.scale;
      for (double& v : out) {
        v = v + sc * tab[r];
        r += q;
        if (r >= p) r -= p;
      }
      c.residue = r;
    } else {
      std::uint64_t a = c.acc;
      for (double& v : out) {
        v = v + c.scale * waveform(c, a);
        a += c.inc;
      }
      c.acc = a;
    }
  }
  for (auto& t : tables_) {
    const std::size_t size = t.values.size();
    std::size_t pos = t.pos;
    for (double& v : out) {
      v = v + t.values[pos];
      if (++pos == size) pos = 0;
    }
    t.pos = pos;
  }
  // The deviates of a stream drawn a chunk at a time (PortableNormal::fill: the same values in
  // the same order as one call per sample, their transforms on lanes).
  static constexpr std::size_t kChunk = 256;
  std::array<double, kChunk> dev;
  const auto chunks = [&out, &dev](PortableNormal& normal, auto&& use) {
    for (std::size_t at = 0; at < out.size(); at += kChunk) {
      const std::size_t len = std::min(kChunk, out.size() - at);
      normal.fill(std::span<double>(dev.data(), len));
      for (std::size_t j = 0; j < len; ++j) use(out[at + j], dev[j]);
    }
  };
  for (auto& z : resonators_) {
    chunks(z.normal, [&z](double& v, double n) {
      const double y = z.c[0] * z.x[0] + z.c[1] * z.x[1];
      const double x0 = z.phi[0][0] * z.x[0] + z.phi[0][1] * z.x[1] + z.g[0] * n;
      const double x1 = z.phi[1][0] * z.x[0] + z.phi[1][1] * z.x[1] + z.g[1] * n;
      z.x[0] = x0;
      z.x[1] = x1;
      v = v + y;
    });
  }
  for (auto& z : noise_) {
    if (z.std_dev == 0.0) continue;
    const double sd = z.std_dev;
    chunks(z.normal, [sd](double& v, double n) { v = v + sd * n; });
  }
  k_ += static_cast<std::int64_t>(out.size());
}

double SignalGenerator::next() noexcept {
  double v = 0.0;
  fill(std::span<double>(&v, 1));
  return v;
}

void SignalGenerator::to_fixed_point(Periodic& c) noexcept {
  if (!c.tabulated) return;
  c.acc = static_cast<std::uint64_t>((static_cast<U128>(c.residue) << 64) / c.p);
  c.tabulated = false;
}

bool SignalGenerator::scale(int index, double factor) noexcept {
  if (index < -1 || index >= static_cast<int>(periodic_.size()) || !std::isfinite(factor)) {
    return false;
  }
  for (int i = 0; i < static_cast<int>(periodic_.size()); ++i) {
    if (index == -1 || index == i) periodic_[i].scale *= factor;
  }
  return true;
}

bool SignalGenerator::phase_jump(int index, double delta_rad) noexcept {
  if (index < -1 || index >= static_cast<int>(periodic_.size()) || !std::isfinite(delta_rad)) {
    return false;
  }
  double frac = delta_rad / kTwoPi;
  frac -= std::floor(frac);
  for (int i = 0; i < static_cast<int>(periodic_.size()); ++i) {
    if (index != -1 && index != i) continue;
    Periodic& c = periodic_[i];
    if (c.tabulated) {
      const double steps = frac * static_cast<double>(c.p);
      const double whole = std::round(steps);
      if (std::abs(steps - whole) <= 1e-9 * static_cast<double>(c.p)) {
        c.residue = (c.residue + static_cast<std::uint64_t>(whole)) % c.p;
        continue;
      }
      to_fixed_point(c);
    }
    const long double scaled = static_cast<long double>(frac) * 0x1.0p64L + 0.5L;
    c.acc += scaled < 0x1.0p64L ? static_cast<std::uint64_t>(scaled) : 0;
  }
  return true;
}

bool SignalGenerator::set_frequency(int index, double f0_hz) noexcept {
  if (index < -1 || index >= static_cast<int>(periodic_.size()) || !std::isfinite(f0_hz) ||
      !(f0_hz > 0)) {
    return false;
  }
  for (int i = 0; i < static_cast<int>(periodic_.size()); ++i) {
    if (index != -1 && index != i) continue;
    const Periodic& c = periodic_[i];
    int mo = 1;
    for (const auto& h : c.harmonics) mo = std::max(mo, h.order);
    if (!(f0_hz * mo < 0.5 * fs_)) return false;
  }
  for (int i = 0; i < static_cast<int>(periodic_.size()); ++i) {
    if (index != -1 && index != i) continue;
    Periodic& c = periodic_[i];
    to_fixed_point(c);
    c.f0_hz = f0_hz;
    c.inc = increment(f0_hz, dt_);
  }
  return true;
}

ResonatorMatrices discretize_resonance(const Resonance& r, double dt) {
  if (!(std::isfinite(r.frequency_hz) && r.frequency_hz > 0) ||
      !(std::isfinite(r.damping) && r.damping > 0 && r.damping < 1) ||
      !(std::isfinite(dt) && dt > 0)) {
    throw std::invalid_argument("resonance: frequency_hz = " + num(r.frequency_hz) +
                                ", damping = " + num(r.damping) + ", dt = " + num(dt) +
                                ": need frequency > 0, damping in (0, 1), dt > 0");
  }
  const double w = kTwoPi * r.frequency_hz;
  Matrix a(2, 2), b(2, 1), c(1, 2), d(1, 1);
  a << 0.0, 1.0, -w * w, -2.0 * r.damping * w;
  b << 0.0, 2.0 * r.damping * w * w;
  c << 1.0, 0.0;
  d << 0.0;
  const StateSpace zd = c2d(StateSpace(a, b, c, d), dt);
  ResonatorMatrices m{};
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) m.phi[i][j] = zd.A()(i, j);
    m.gamma[i] = zd.B()(i, 0);
    m.c[i] = zd.C()(0, i);
  }
  return m;
}

}  // namespace smlc
