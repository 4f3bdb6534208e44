#include "smlc/analysis/repetitive.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "smlc/io/results.hpp"

namespace smlc::analysis {

namespace {
std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
}  // namespace

double repetitive_q_response(const RepetitiveConfig& c, double fs, double f_hz) {
  std::vector<double> taps(static_cast<std::size_t>(2 * c.q_half_order + 1));
  (void)repetitive_q_taps(c, 1.0 / fs, taps);
  const double w = 2.0 * std::numbers::pi * f_hz / fs;
  double q = taps[static_cast<std::size_t>(c.q_half_order)];
  for (int j = 1; j <= c.q_half_order; ++j) {
    q += 2.0 * taps[static_cast<std::size_t>(c.q_half_order + j)] * std::cos(w * j);
  }
  return q;
}

int periods_to(double factor, double ratio) {
  if (!(factor < 1)) return -1;
  if (factor <= 0) return 0;
  return static_cast<int>(std::ceil(std::log(ratio) / std::log(factor)));
}

RepetitiveCheck check_repetitive(const RepetitiveConfig& c, double fs, const StateSpace& t_map,
                                 int harmonics, int grid) {
  const InitStatus st = check_config(c, 1.0 / fs);
  if (st != InitStatus::kOk) {
    throw std::invalid_argument(std::string("repetitive controller: the kernel refuses the "
                                            "configuration: ") +
                                to_string(st));
  }
  if (!t_map.is_discrete() || t_map.ninputs() != 1 || t_map.noutputs() != 1 ||
      std::abs(t_map.dt() * fs - 1.0) > 1e-9) {
    throw std::invalid_argument(
        "repetitive controller: the loop map w -> e must be discrete SISO at 1/fs");
  }
  RepetitiveCheck out;
  out.period_samples = repetitive_period_samples(c.period_s, 1.0 / fs);
  out.period_error_s = c.period_s - static_cast<double>(out.period_samples) / fs;
  const double nyq = 0.5 * fs;
  out.band_hz = c.q_half_order > 0 ? c.q_cutoff_hz : nyq;
  const int n = std::max(grid, 16);
  Vector f(n + 1 + harmonics + 1);
  for (int i = 0; i <= n; ++i) f(i) = nyq * i / n;
  const double f1 = fs / static_cast<double>(out.period_samples);
  for (int h = 0; h <= harmonics; ++h) f(n + 1 + h) = std::min(h * f1, nyq);
  const ComplexVector t = frequency_response(t_map, f);
  auto factor = [&](Eigen::Index i, bool with_q) {
    const double w = 2.0 * std::numbers::pi * f(i) / fs;
    const std::complex<double> lead = std::polar(1.0, w * c.lead_samples);
    const double inner = std::abs(1.0 - c.kr * lead * t(i));
    return with_q ? std::abs(repetitive_q_response(c, fs, f(i))) * inner : inner;
  };
  for (int i = 0; i <= n; ++i) {
    const double l = factor(i, true);
    if (l > out.worst_factor) {
      out.worst_factor = l;
      out.worst_hz = f(i);
    }
    if (f(i) <= out.band_hz) {
      const double b = factor(i, false);
      if (b > out.band_worst_factor) {
        out.band_worst_factor = b;
        out.band_worst_hz = f(i);
      }
    }
  }
  for (int h = 0; h <= harmonics && h * f1 <= nyq; ++h) {
    out.harmonic_hz.push_back(h * f1);
    out.harmonic_factor.push_back(factor(n + 1 + h, true));
  }
  out.stable = out.worst_factor < 1.0;
  const std::string band = "the Q-filter's band 0.." + g4(out.band_hz) + " Hz";
  if (out.stable) {
    out.message = "repetitive controller stable: |Q (1 - k_r z^k T)| <= " + g4(out.worst_factor) +
                  " < 1 over 0.." + g4(nyq) + " Hz (largest at " + g4(out.worst_hz) +
                  " Hz); within " + band + " |1 - k_r z^k T| <= " + g4(out.band_worst_factor);
  } else {
    const bool inside = out.worst_hz <= out.band_hz;
    out.message = "repetitive controller unstable: |Q (1 - k_r z^k T)| = " + g4(out.worst_factor) +
                  " >= 1 at " + g4(out.worst_hz) + " Hz (" + (inside ? "inside " : "outside ") +
                  band + "): lower k_r = " + g4(c.kr) +
                  ", change the lead k = " + std::to_string(c.lead_samples) +
                  " samples to match T's phase, or lower the "
                  "Q cutoff below that frequency";
  }
  if (out.period_error_s != 0) {
    out.message += "; the period T = " + io::shortest(c.period_s) +
                   " s is rounded to N = " + std::to_string(out.period_samples) +
                   " samples (error " + g4(out.period_error_s) + " s)";
  }
  return out;
}

}  // namespace smlc::analysis
