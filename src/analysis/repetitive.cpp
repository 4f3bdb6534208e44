#include "smlc/analysis/repetitive.hpp"

#include <algorithm>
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
    // Where the loop itself blocks w (k_r |T| < 1e-9, e.g. 0 Hz under an integrating baseline)
    // the RC acts on nothing: lambda = Q there, |Q| <= 1 is the marginal memory of content e
    // does not have; not counted.
    if (c.kr * std::abs(t(i)) < 1e-9 && l <= 1.0 + 1e-12) continue;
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

RepetitiveTuning tune_repetitive(const RepetitiveConfig& base, bool tune_q, bool tune_lead,
                                 bool tune_kr, double fs, const StateSpace& t_map,
                                 const std::vector<double>& learn_hz, double target) {
  if (learn_hz.empty()) throw std::invalid_argument("repetitive tuning: no frequency to learn");
  const double nyq = 0.5 * fs;
  const std::int64_t n_period = repetitive_period_samples(base.period_s, 1.0 / fs);
  constexpr int kGrid = 1000;
  const auto nl = static_cast<Eigen::Index>(learn_hz.size());
  Vector f(kGrid + 1 + nl);
  for (int i = 0; i <= kGrid; ++i) f(i) = nyq * i / kGrid;
  double f_max = 0, f_ref = -1;
  for (Eigen::Index h = 0; h < nl; ++h) {
    const double fh = learn_hz[static_cast<std::size_t>(h)];
    f(kGrid + 1 + h) = fh;
    f_max = std::max(f_max, fh);
    if (fh > 0 && (f_ref < 0 || fh < f_ref)) f_ref = fh;
  }
  if (f_ref < 0) f_ref = learn_hz.front();
  const ComplexVector t = frequency_response(t_map, f);
  Vector ref(1);
  ref(0) = f_ref;
  const double t_ref = std::abs(frequency_response(t_map, ref)(0));
  if (!(t_ref > 0) || !std::isfinite(t_ref)) {
    throw std::invalid_argument("repetitive tuning: |T| at " + g4(f_ref) + " Hz is " + g4(t_ref) +
                                ": nothing to scale k_r by");
  }
  // A loop that rejects 0 Hz itself (an integrator: T(1) = 0) leaves |lambda(0)| = |Q(0)| = 1
  // whatever k_r: nothing to learn there; the margin is asked of the other frequencies.
  const bool dc_free = std::abs(t(0)) < 1e-9 * t_ref;
  std::vector<RepetitiveConfig> qs;
  if (!tune_q) {
    qs.push_back(base);
  } else {
    RepetitiveConfig q1 = base;
    q1.q_half_order = 0;
    q1.q_cutoff_hz = 0;
    qs.push_back(q1);
    for (double r : {0.25, 0.15, 0.1, 0.05, 0.025, 0.0125}) {
      RepetitiveConfig q = base;
      q.q_half_order = 16;
      q.q_cutoff_hz = r * fs;
      if (q.q_cutoff_hz > 1.5 * f_max && q.q_cutoff_hz < nyq) qs.push_back(q);
    }
  }
  RepetitiveTuning best;
  std::string tried;
  for (const RepetitiveConfig& qc : qs) {
    Vector qv(f.size());
    for (Eigen::Index i = 0; i < f.size(); ++i)
      qv(i) = std::abs(repetitive_q_response(qc, fs, f(i)));
    const int k_hi =
        tune_lead ? static_cast<int>(std::min<std::int64_t>(64, n_period - qc.q_half_order - 1))
                  : base.lead_samples;
    const int k_lo = tune_lead ? 0 : base.lead_samples;
    struct Cand {
      double score, worst, r, kr;
      int k;
    };
    std::vector<Cand> cands;
    for (int k = k_lo; k <= k_hi; ++k) {
      Vector lead_re(f.size()), lead_im(f.size());
      for (Eigen::Index i = 0; i < f.size(); ++i) {
        const std::complex<double> z =
            std::polar(1.0, 2.0 * std::numbers::pi * f(i) / fs * k) * t(i);
        lead_re(i) = z.real();
        lead_im(i) = z.imag();
      }
      const int gn = tune_kr ? 61 : 1;
      for (int g = 0; g < gn; ++g) {
        const double kr = tune_kr ? std::pow(10.0, -2.0 + 3.0 * g / 60.0) / t_ref : base.kr;
        // The margin: at every frequency the contraction keeps at least 1 % of the learning's
        // own term, |lambda| <= 1 - 0.01 min(1, k_r |Q T|) (a loop that blocks w there, T ~ 0,
        // leaves |lambda| = |Q| <= 1: nothing to learn).
        double worst = 0;
        bool ok = true;
        for (int i = dc_free ? 1 : 0; i <= kGrid && ok; ++i) {
          const double l = qv(i) * std::hypot(1.0 - kr * lead_re(i), kr * lead_im(i));
          const double act = std::min(1.0, kr * qv(i) * std::abs(t(i)));
          ok = l <= 1.0 - 0.01 * act + 1e-12;
          worst = std::max(worst, l);
        }
        if (!ok) continue;
        double r = 0;
        for (Eigen::Index h = 0; h < nl; ++h) {
          const Eigen::Index i = kGrid + 1 + h;
          r = std::max(r, qv(i) * std::hypot(1.0 - kr * lead_re(i), kr * lead_im(i)));
        }
        const double score = std::abs(std::log(std::max(r, 1e-300)) - std::log(target));
        cands.push_back({score, worst, r, kr, k});
      }
    }
    // Best first: the score, ties (within 1e-3) to the smaller max |lambda|, then the grid order.
    std::stable_sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
      const double qa = std::floor(a.score / 1e-3), qb = std::floor(b.score / 1e-3);
      if (qa != qb) return qa < qb;
      return a.worst < b.worst;
    });
    bool any = false;
    for (std::size_t i = 0; i < cands.size() && i < 32 && !any; ++i) {
      RepetitiveConfig cand = qc;
      cand.lead_samples = cands[i].k;
      cand.kr = cands[i].kr;
      if (!check_repetitive(cand, fs, t_map, 0).stable) continue;
      any = true;
      best.found = true;
      best.config = cand;
      best.slowest_factor = cands[i].r;
      best.worst_factor = cands[i].worst;
    }
    tried += (tried.empty() ? "" : ", ") + (qc.q_half_order == 0
                                                ? std::string("Q = 1")
                                                : "m = " + std::to_string(qc.q_half_order) +
                                                      " f_c = " + g4(qc.q_cutoff_hz) + " Hz");
    if (any) break;
  }
  if (!best.found) {
    best.message =
        "no configuration with |Q (1 - k_r z^k T)| <= 1 - 0.01 min(1, k_r |Q T|) "
        "over 0..Nyquist (tried " +
        tried + ", leads 0..64, k_r = 0.01..10 / |T(" + g4(f_ref) + " Hz)|)";
    return best;
  }
  const RepetitiveConfig& c = best.config;
  best.message = "k_r = " + g4(c.kr) + ", lead " + std::to_string(c.lead_samples) + " samples, " +
                 (c.q_half_order == 0 ? std::string("Q = 1")
                                      : "Q of " + std::to_string(2 * c.q_half_order + 1) +
                                            " taps, f_c = " + g4(c.q_cutoff_hz) + " Hz") +
                 ": slowest learned frequency " + g4(best.slowest_factor) + " per period (target " +
                 g4(target) + "), max |lambda| " + g4(best.worst_factor);
  return best;
}

}  // namespace smlc::analysis
