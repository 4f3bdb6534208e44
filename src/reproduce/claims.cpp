// The paper's claims: measured numbers and verdicts, computed from the scenario results.
#include "smlc/reproduce/claims.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "smlc/analysis/loop_response.hpp"
#include "smlc/analysis/metrics.hpp"

namespace smlc::reproduce {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string g3(double v) {
  if (!std::isfinite(v)) return v > 0 ? "inf" : "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}
std::string f1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
std::string pct(double ratio) { return g3(100 * ratio) + " %"; }
std::string periods(const std::optional<int>& p) {
  return p ? "period " + std::to_string(*p) : "never";
}

const RunResult& first_run(const ScenarioResult& s) {
  if (s.runs.empty()) throw std::invalid_argument(s.id + ": no runs");
  return s.runs.front();
}
const RunResult& run_named(const ScenarioResult& s, const std::string& name) {
  const RunResult* r = find_run(s, name);
  if (!r) throw std::invalid_argument(s.id + ": no run named " + name);
  return *r;
}
const scenario::ControllerOutcome& ctl(const RunResult& r, const std::string& name) {
  const scenario::ControllerOutcome* c = find_controller(r, name);
  if (!c) throw std::invalid_argument(r.name + ": no controller named " + name);
  return *c;
}
double pd_steady(const RunResult& r) {
  const auto& m = ctl(r, "pd").metrics;
  if (!m.steady_rms_um) throw std::invalid_argument(r.name + ": pd has no steady RMS");
  return *m.steady_rms_um;
}
double harmonic(const scenario::ControllerOutcome& c, double f_hz) {
  const auto it = c.metrics.harmonics_um.find(f_hz);
  return it == c.metrics.harmonics_um.end() ? std::nan("") : it->second;
}
double db(double ratio) { return 20 * std::log10(ratio); }
bool converges(const LearnerFacts& f) { return f.status == "ok" && f.factor < 1; }

const std::vector<double>& trace_e(const RunResult& r, const std::string& name) {
  for (const auto& x : r.output.sim.controllers) {
    if (x.name == name) return x.trace.e_um;
  }
  throw std::invalid_argument(r.name + ": no trace of " + name);
}

// Per learning period RMS of x (recorded every `dec` ticks).
std::vector<double> per_period_rms(const std::vector<double>& x, const scenario::Scenario& s,
                                   std::int64_t dec) {
  std::vector<double> out;
  const auto n = static_cast<std::int64_t>(x.size());
  for (std::int64_t j = 0;; ++j) {
    const std::int64_t i0 =
        (sim::period_start_tick(s.sample_rate_hz, s.period_s(), j) + dec - 1) / dec;
    const std::int64_t i1 =
        (sim::period_start_tick(s.sample_rate_hz, s.period_s(), j + 1) + dec - 1) / dec;
    if (i1 > n || i1 <= i0) break;
    double sq = 0;
    for (std::int64_t i = i0; i < i1; ++i)
      sq += x[static_cast<std::size_t>(i)] * x[static_cast<std::size_t>(i)];
    out.push_back(std::sqrt(sq / static_cast<double>(i1 - i0)));
  }
  return out;
}

std::optional<int> first_staying_below(const std::vector<double>& x, double threshold) {
  return analysis::periods_below(x, threshold);
}

}  // namespace

const char* to_string(Verdict v) noexcept {
  switch (v) {
    case Verdict::kHolds:
      return "holds";
    case Verdict::kHoldsWithOtherSetting:
      return "holds_with_other_setting";
    case Verdict::kDoesNotHold:
      return "does_not_hold";
  }
  return "does_not_hold";
}

LearnerFacts learner_facts(const RunResult& r, const std::string& name) {
  const scenario::ControllerOutcome& c = ctl(r, name);
  LearnerFacts f;
  f.name = name;
  f.status = sim::to_string(c.status);
  for (const auto& cc : r.output.scenario.controllers) {
    if (cc.name == name) {
      f.N = cc.smlc.N;
      f.lead_samples = cc.smlc.lead_samples;
    }
  }
  if (c.convergence) {
    f.factor = c.convergence->exact.factor_per_period;
    f.phase_limit_hz = c.convergence->frequency.phase_limit_hz;
    f.basis_content_hz = c.convergence->frequency.basis_content_hz;
    f.natural_gain = c.convergence->natural_gain;
  } else {
    f.factor = std::nan("");
  }
  const double pd = pd_steady(r);
  f.min_ratio = kInf;
  for (std::size_t i = 0; i < c.metrics.period_rms_um.size(); ++i) {
    const double q = c.metrics.period_rms_um[i] / pd;
    f.ratio_to_pd.push_back(q);
    if (q < f.min_ratio) {
      f.min_ratio = q;
      f.min_period = static_cast<int>(i) + 1;
    }
  }
  f.last_ratio = f.ratio_to_pd.empty() ? std::nan("") : f.ratio_to_pd.back();
  if (c.status == sim::RunStatus::kDiverged) f.last_ratio = kInf;
  f.periods_to_1pct = c.metrics.periods_to_1pct;
  f.periods_to_10pct = c.metrics.periods_to_10pct;
  return f;
}

// ---------------------------------------------------------------- PD cannot cope (Fig. 5)
PdCopeAssessment assess_pd_cannot_cope(const ScenarioResult& fig5) {
  const RunResult& r = first_run(fig5);
  PdCopeAssessment a;
  const auto& pd = ctl(r, "pd");
  a.pd_steady_rms_um = pd_steady(r);
  const auto& pr = pd.metrics.period_rms_um;
  a.pd_first_over_last = pr.empty() ? std::nan("") : pr.front() / pr.back();
  a.pd_60hz_um = harmonic(pd, r.output.scenario.disturbance.f0_hz);
  a.best_smlc_steady_rms_um = kInf;
  for (const auto& c : r.output.controllers) {
    if (c.learning && c.metrics.steady_rms_um &&
        *c.metrics.steady_rms_um < a.best_smlc_steady_rms_um) {
      a.best_smlc_steady_rms_um = *c.metrics.steady_rms_um;
      a.best_smlc = c.name;
    }
  }
  if (r.pd_margins) {
    a.pd_crossover_hz = r.pd_margins->crossover_hz;
    a.pd_crossings = static_cast<int>(r.pd_margins->crossings_hz.size());
    a.pd_phase_margin_deg = r.pd_first_crossing_phase_margin_deg;
  }
  return a;
}

Claim claim_pd_cannot_cope(const PdCopeAssessment& a) {
  Claim c;
  c.claim = "PD cannot cope with the periodic disturbance";
  c.scenario = "fig5";
  c.measured = "PD steady RMS " + g3(a.pd_steady_rms_um) + " um (60 Hz component " +
               g3(a.pd_60hz_um) + " um), period 1 / last period RMS = " + g3(a.pd_first_over_last) +
               "; best SMLC (" + a.best_smlc + ") " + g3(a.best_smlc_steady_rms_um) + " um";
  // No period-to-period improvement (within 10 %) and at least 10x worse than learning.
  const bool flat = std::abs(a.pd_first_over_last - 1) < 0.1;
  const bool worse = a.pd_steady_rms_um > 10 * a.best_smlc_steady_rms_um;
  c.verdict = flat && worse ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why = "A linear PD (crossover " + f1(a.pd_crossover_hz) + " Hz, phase margin " +
          f1(a.pd_phase_margin_deg) + " deg at the first of " + std::to_string(a.pd_crossings) +
          " 0 dB crossings) only attenuates the disturbance by its loop gain at 60 Hz and its "
          "harmonics; it has no memory of the period, so its error repeats unchanged period "
          "after period.";
  return c;
}

// --------------------------------------------------------- five learning periods (Fig. 5)
FivePeriodsAssessment assess_five_periods(const ScenarioResult& fig5) {
  const RunResult& r = first_run(fig5);
  FivePeriodsAssessment a;
  a.paper = learner_facts(r, "smlc_paper");
  a.working = learner_facts(r, "smlc");
  if (find_controller(r, "smlc_lead")) a.lead = learner_facts(r, "smlc_lead");
  const auto at5 = [](const LearnerFacts& f) {
    return f.ratio_to_pd.size() >= 5 ? f.ratio_to_pd[4] : std::nan("");
  };
  a.paper_ratio_at_5 = at5(a.paper);
  a.working_ratio_at_5 = at5(a.working);
  return a;
}

Claim claim_five_periods(const FivePeriodsAssessment& a) {
  Claim c;
  c.claim = "repetitive error eliminated after five learning periods";
  c.scenario = "fig5";
  const auto& p = a.paper;
  const auto& w = a.working;
  c.measured = "per-period RMS / PD's at period 5: " + w.name + " (N = " + std::to_string(w.N) +
               ") " + pct(a.working_ratio_at_5) + ", below 1 % from " + periods(w.periods_to_1pct) +
               "; " + p.name + " (N = " + std::to_string(p.N) + ", the paper's law) " +
               pct(a.paper_ratio_at_5) + ", lowest " + pct(p.min_ratio) + " at period " +
               std::to_string(p.min_period) + ", " + pct(p.last_ratio) + " at period " +
               std::to_string(p.ratio_to_pd.size()) +
               (a.lead ? "; " + a.lead->name + " (N = " + std::to_string(a.lead->N) + ", lead " +
                             std::to_string(a.lead->lead_samples) + ") below 1 % from " +
                             periods(a.lead->periods_to_1pct)
                       : "");
  const bool paper_ok = converges(p) && p.periods_to_1pct && *p.periods_to_1pct <= 5;
  const bool working_ok = converges(w) && w.periods_to_1pct && *w.periods_to_1pct <= 5;
  c.verdict = paper_ok     ? Verdict::kHolds
              : working_ok ? Verdict::kHoldsWithOtherSetting
                           : Verdict::kDoesNotHold;
  c.why = "With N = " + std::to_string(p.N) + " the basis carries content up to " +
          g3(p.basis_content_hz) + " Hz, beyond the " + g3(p.phase_limit_hz) +
          " Hz where the map w~ -> K s leaves +-90 deg, so the gradient law diverges (factor " +
          g3(p.factor) + " per period) after looking converged; N = " + std::to_string(w.N) +
          " (content " + g3(w.basis_content_hz) + " Hz) converges with factor " + g3(w.factor) +
          (a.lead ? ", and a " + std::to_string(a.lead->lead_samples) +
                        "-sample phase lead rescues N = " + std::to_string(a.lead->N) +
                        " (factor " + g3(a.lead->factor) + ")"
                  : "") +
          ".";
  return c;
}

// ------------------------------------------------------------------ spectrum (Fig. 6)
SpectrumAssessment assess_spectrum(const ScenarioResult& fig6) {
  const RunResult& r = first_run(fig6);
  SpectrumAssessment a;
  const double f0 = r.output.scenario.disturbance.f0_hz;
  const auto& pd = ctl(r, "pd");
  a.pd_60hz_um = harmonic(pd, f0);
  const auto& paper = ctl(r, "smlc_paper");
  const auto& work = ctl(r, "smlc");
  a.paper_status = sim::to_string(paper.status);
  a.paper_60hz_db =
      paper.status == sim::RunStatus::kOk ? db(harmonic(paper, f0) / a.pd_60hz_um) : std::nan("");
  a.paper_steady_over_pd =
      paper.metrics.steady_rms_um ? *paper.metrics.steady_rms_um / pd_steady(r) : kInf;
  a.working_60hz_db = db(harmonic(work, f0) / a.pd_60hz_um);
  a.working_worst_harmonic_db = -kInf;
  for (double f : r.output.scenario.harmonic_frequencies_hz()) {
    if (f == 0) continue;
    a.working_worst_harmonic_db =
        std::max(a.working_worst_harmonic_db, db(harmonic(work, f) / harmonic(pd, f)));
  }
  return a;
}

Claim claim_spectrum(const SpectrumAssessment& a) {
  Claim c;
  c.claim = "60 Hz component removed from the spectrum";
  c.scenario = "fig6";
  c.measured = "60 Hz component after convergence relative to PD's (" + g3(a.pd_60hz_um) +
               " um): smlc " + f1(a.working_60hz_db) +
               " dB (every disturbance harmonic at "
               "least " +
               f1(-a.working_worst_harmonic_db) + " dB down); smlc_paper " +
               (std::isfinite(a.paper_60hz_db) ? f1(a.paper_60hz_db) + " dB" : "n/a") +
               " with total error " + g3(a.paper_steady_over_pd) + " x PD's (" + a.paper_status +
               ")";
  // "Removed": at least 40 dB below PD's (1 %), with the total error also below PD's.
  const bool paper_ok =
      std::isfinite(a.paper_60hz_db) && a.paper_60hz_db <= -40 && a.paper_steady_over_pd < 1;
  const bool working_ok = a.working_60hz_db <= -40;
  c.verdict = paper_ok     ? Verdict::kHolds
              : working_ok ? Verdict::kHoldsWithOtherSetting
                           : Verdict::kDoesNotHold;
  c.why = paper_ok ? "The learned feedforward cancels the disturbance at 60 Hz and its harmonics."
                   : "The learned feedforward of the working setting cancels 60 Hz and its "
                     "harmonics; N = 100 with the paper's law is diverging at frequencies above "
                     "the phase limit, so its spectrum grows there even where 60 Hz is small.";
  return c;
}

// --------------------------------------------------------------------- noise (Fig. 7)
NoiseAssessment assess_noise(const ScenarioResult& fig7) {
  NoiseAssessment a;
  const RunResult& noisy = run_named(fig7, "noise");
  const RunResult& clean = run_named(fig7, "no_noise");
  const RunResult& only = run_named(fig7, "noise_only");
  a.input_noise_std_a = noisy.output.scenario.disturbance.input_noise_std_a;
  a.measurement_noise_std_um = noisy.output.scenario.sensor.noise_std_um;
  const auto& en = trace_e(noisy, "smlc");
  const auto& eo = trace_e(only, "smlc");
  const auto& ec = trace_e(clean, "smlc");
  const std::size_t n = std::min({en.size(), eo.size(), ec.size()});
  std::vector<double> rep(n);
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rep[i] = en[i] - eo[i];
    worst = std::max(worst, std::abs(rep[i] - ec[i]));
    scale = std::max(scale, std::abs(ec[i]));
  }
  a.superposition_error = worst / scale;
  const double pd = pd_steady(clean);
  const std::int64_t dec = noisy.output.sim.decimation;
  a.repetitive_noise = per_period_rms(rep, noisy.output.scenario, dec);
  a.repetitive_clean =
      per_period_rms(std::vector<double>(ec.begin(), ec.begin() + static_cast<std::ptrdiff_t>(n)),
                     clean.output.scenario, dec);
  for (double& v : a.repetitive_noise) v /= pd;
  for (double& v : a.repetitive_clean) v /= pd;
  a.periods_to_1pct_noise = first_staying_below(a.repetitive_noise, 0.01);
  a.periods_to_1pct_clean = first_staying_below(a.repetitive_clean, 0.01);
  const auto& pdn = ctl(noisy, "pd").metrics;
  const auto& smn = ctl(noisy, "smlc").metrics;
  a.total_rms_pd_um = pdn.steady_rms_um.value_or(std::nan(""));
  a.total_rms_smlc_um = smn.steady_rms_um.value_or(std::nan(""));
  a.nrpe_3sigma_pd_um = pdn.nrpe_3sigma_um.value_or(std::nan(""));
  a.nrpe_3sigma_smlc_um = smn.nrpe_3sigma_um.value_or(std::nan(""));
  a.pd_u_rms_a = pdn.u_rms_a.value_or(std::nan(""));
  return a;
}

Claim claim_noise(const NoiseAssessment& a) {
  Claim c;
  c.claim = "robust to white noise, convergence not degraded";
  c.scenario = "fig7";
  c.measured = "sigma_u = " + g3(1e3 * a.input_noise_std_a) +
               " mA, sigma_y = " + g3(a.measurement_noise_std_um) +
               " um: smlc's repetitive error (run with noise minus noise alone) stays below 1 % "
               "of PD's from " +
               periods(a.periods_to_1pct_noise) + ", without noise from " +
               periods(a.periods_to_1pct_clean) + " (the two differ by " +
               g3(a.superposition_error) + " of the error's peak); total steady RMS with noise " +
               g3(a.total_rms_smlc_um) + " um vs PD " + g3(a.total_rms_pd_um) +
               " um; NRPE 3 sigma " + g3(a.nrpe_3sigma_smlc_um) + " um vs PD " +
               g3(a.nrpe_3sigma_pd_um) + " um; PD current " + g3(a.pd_u_rms_a) + " A RMS";
  // Superposition to 1e-9 of the peak (rounding of two runs ~1e-15; a margin for long runs).
  const bool same = a.superposition_error < 1e-9 && a.periods_to_1pct_noise &&
                    a.periods_to_1pct_clean && *a.periods_to_1pct_noise == *a.periods_to_1pct_clean;
  c.verdict = same ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      "With Q = 0 the SMLC loop is linear (the learning law is linear in s), so the noise "
      "adds its own response and leaves the repetitive convergence exactly as without "
      "noise; the price is in the non-repeatable error (+" +
      pct(a.nrpe_3sigma_smlc_um / a.nrpe_3sigma_pd_um - 1) +
      ": the coefficients pick up noise) and a noise floor that hides the repetitive error "
      "in the total, and the PD current is far beyond a real VCM's.";
  return c;
}

// ------------------------------------------------------------ frequency (Fig. 8, 1 kHz)
FrequencyAssessment assess_frequency(const ScenarioResult& fig8) {
  FrequencyAssessment a;
  for (const RunResult& r : fig8.runs) {
    FrequencyRow row;
    row.f0_hz = r.output.scenario.disturbance.f0_hz;
    row.paper = learner_facts(r, "smlc_paper");
    row.working = learner_facts(r, "smlc");
    row.pd_steady_rms_um = pd_steady(r);
    a.rows.push_back(row);
  }
  std::sort(a.rows.begin(), a.rows.end(),
            [](const FrequencyRow& x, const FrequencyRow& y) { return x.f0_hz < y.f0_hz; });
  a.paper_monotone = !a.rows.empty();
  a.working_all_converge = !a.rows.empty();
  double prev = 0;
  for (const FrequencyRow& row : a.rows) {
    const double p = row.paper.periods_to_10pct ? *row.paper.periods_to_10pct : kInf;
    if (p < prev) a.paper_monotone = false;
    prev = p;
    if (!converges(row.working) || !row.working.periods_to_10pct) a.working_all_converge = false;
  }
  return a;
}

Claim claim_frequency(const FrequencyAssessment& a) {
  Claim c;
  c.claim = "the lower the disturbance frequency, the faster the convergence";
  c.scenario = "fig8";
  std::string p, w;
  for (const FrequencyRow& r : a.rows) {
    const std::string f = g3(r.f0_hz) + " Hz: ";
    p += (p.empty() ? "" : ", ") + f +
         (r.paper.periods_to_10pct ? std::to_string(*r.paper.periods_to_10pct) : "never");
    w += (w.empty() ? "" : ", ") + f +
         (r.working.periods_to_10pct ? std::to_string(*r.working.periods_to_10pct) : "never");
  }
  c.measured = "periods to stay below 10 % of PD's error, fixed KL (smlc_paper): " + p +
               "; tuned per frequency (smlc): " + w;
  c.verdict = a.paper_monotone ? Verdict::kHolds : Verdict::kDoesNotHold;
  std::string factors;
  for (const FrequencyRow& r : a.rows) {
    factors += (factors.empty() ? "" : ", ") + g3(r.paper.factor);
  }
  c.why =
      "With one fixed KL the natural gain KL h/K falls as 1/f0 (h = T/N), and the basis "
      "content N f0/2 passes the ~" +
      g3(a.rows.empty() ? 0 : a.rows.front().paper.phase_limit_hz) +
      " Hz phase limit of the 1 kHz loop above ~1.6 Hz, so the predicted factor per period "
      "is " +
      factors +
      " (ascending f0): slower, then slowly diverging; a per-frequency setting "
      "(smaller N, 2-sample lead) converges at every frequency" +
      (a.working_all_converge ? "" : " but one") + ".";
  return c;
}

// ---------------------------------------------------- degradation (Figs. 12-13, 1 kHz)
DegradeAssessment assess_degrade(const ScenarioResult& fig13) {
  DegradeAssessment a;
  for (const RunResult& r : fig13.runs) {
    DegradeRow row;
    row.run = r.name;
    row.f0_hz = r.output.scenario.disturbance.f0_hz;
    row.io_delay_samples = r.output.scenario.sensor.delay_samples;
    row.paper = learner_facts(r, "smlc_paper");
    row.pd_steady_rms_um = pd_steady(r);
    a.rows.push_back(row);
  }
  std::stable_sort(a.rows.begin(), a.rows.end(), [](const DegradeRow& x, const DegradeRow& y) {
    return x.io_delay_samples != y.io_delay_samples ? x.io_delay_samples < y.io_delay_samples
                                                    : x.f0_hz < y.f0_hz;
  });
  // Strictly increasing last-period ratio with f0, and every higher f0 worse than the lowest.
  const auto increasing = [&](int delay, bool strict) {
    double prev = -1, lowest = -1;
    int n = 0;
    for (const DegradeRow& r : a.rows) {
      if (r.io_delay_samples != delay) continue;
      if (n == 0) lowest = r.paper.last_ratio;
      if (strict && !(r.paper.last_ratio > prev)) return false;
      if (n > 0 && !(r.paper.last_ratio > lowest)) return false;
      prev = r.paper.last_ratio;
      ++n;
    }
    return n >= 2;
  };
  a.degrades_no_delay = increasing(0, true);
  a.degrades_with_delay = increasing(1, true);
  a.lowest_best_with_delay = increasing(1, false);
  return a;
}

Claim claim_degrade(const DegradeAssessment& a) {
  Claim c;
  c.claim = "at 1 kHz the learning degrades with disturbance frequency";
  c.scenario = "fig13";
  std::string m0, m1;
  for (const DegradeRow& r : a.rows) {
    std::string& m = r.io_delay_samples == 0 ? m0 : m1;
    m += (m.empty() ? "" : ", ") + g3(r.f0_hz) + " Hz " + pct(r.paper.last_ratio) + " (factor " +
         g3(r.paper.factor) + ")";
  }
  c.measured = "SMLC error / PD's after the last of " +
               std::to_string(a.rows.empty() ? 0 : a.rows.front().paper.ratio_to_pd.size()) +
               " periods, N = 100, fixed KL, 0.1 um encoder: no I/O delay " + m0 +
               "; 1 ms I/O delay " + m1;
  // The primary assumption is Table 1's plant without I/O delay; with the delay, 1 Hz must
  // still be the best (5 and 10 Hz both diverge, at delay-dependent rates, so their order
  // depends on the run length).
  c.verdict =
      a.degrades_no_delay && a.lowest_best_with_delay ? Verdict::kHolds : Verdict::kDoesNotHold;
  if (!a.degrades_with_delay && a.lowest_best_with_delay) {
    c.measured +=
        " (with the delay 5 Hz diverges faster than 10 Hz, so the order of those two "
        "depends on the run length)";
  }
  c.why =
      "The cause is not the sampling rate alone: with a fixed KL the natural gain KL h/K "
      "falls as 1/f0, and N = 100 puts basis content (N f0/2) above the ~79 Hz phase limit "
      "of the 1 kHz loop for every f0 above ~1.6 Hz, so 5 and 10 Hz diverge slowly (factor "
      "> 1); an I/O delay lowers the limit and speeds that up.";
  return c;
}

// ---------------------------------------------------------------- rate (Section 4)
RateAssessment assess_rate(const ScenarioResult& sec4) {
  RateAssessment a;
  const RunResult& r20 = run_named(sec4, "fs_20khz");
  const RunResult& r10 = run_named(sec4, "fs_10khz");
  for (const auto& c : r20.output.scenario.controllers) {
    if (c.name == "smlc_paper") a.support_s = 2 * c.smlc.period_s / c.smlc.N;
  }
  const auto ok = [&](const RunResult& r) {
    return a.support_s >= 2 * r.output.scenario.sample_time_s() * (1 - 1e-12);
  };
  a.implementable_20k = ok(r20);
  a.implementable_10k = ok(r10);
  a.refusal_10k = r10.refused_without_allow.value_or("");
  a.paper_20k = learner_facts(r20, "smlc_paper");
  a.paper_10k = learner_facts(r10, "smlc_paper");
  a.working_20k = learner_facts(r20, "smlc");
  a.working_10k = learner_facts(r10, "smlc");
  return a;
}

Claim claim_rate(const RateAssessment& a) {
  Claim c;
  c.claim = "200 Hz with N = 100 needs at least 20 kHz";
  c.scenario = "sec4";
  const auto conv = [](const LearnerFacts& f) {
    return std::string(converges(f) ? "converges" : "diverges") + " (factor " + g3(f.factor) +
           ", error " + pct(f.last_ratio) + " of PD's at the end)";
  };
  c.measured = "d = 2T/N = " + g3(a.support_s * 1e3) + " ms: d >= 2 dt " +
               (a.implementable_20k ? "holds" : "fails") + " at 20 kHz and " +
               (a.implementable_10k ? "holds" : "fails") + " at 10 kHz (validation " +
               (a.refusal_10k.empty() ? "accepts it" : "refuses it") + "); N = 100 " +
               conv(a.paper_20k) + " at 20 kHz and " + conv(a.paper_10k) +
               " at 10 kHz; N = 10 with lead " + conv(a.working_20k) + " at 20 kHz and " +
               conv(a.working_10k) + " at 10 kHz";
  const bool arithmetic = a.implementable_20k && !a.implementable_10k;
  if (arithmetic && converges(a.paper_20k)) {
    c.verdict = Verdict::kHolds;
    c.why = "d >= 2 dt is met from 20 kHz and N = 100 learns there.";
  } else if (converges(a.working_10k)) {
    c.verdict = Verdict::kDoesNotHold;
    c.why = std::string(
                "The implementability arithmetic is right, but 20 kHz is neither "
                "sufficient (N = 100 puts content up to N f0/2 = 10 kHz, far above the ") +
            g3(a.paper_20k.phase_limit_hz) +
            " Hz phase limit, so it diverges) nor necessary (N = 10 with a 0.3 ms lead learns "
            "at 10 kHz).";
  } else if (converges(a.working_20k)) {
    c.verdict = Verdict::kHoldsWithOtherSetting;
    c.why = "Only a smaller N with phase lead learns 200 Hz, and only at 20 kHz.";
  } else {
    c.verdict = Verdict::kDoesNotHold;
    c.why = "No setting tried learns 200 Hz at either rate.";
  }
  return c;
}

// ---------------------------------------------------------------------- all claims
std::vector<Claim> evaluate_claims(const std::vector<ScenarioResult>& results) {
  const auto get = [&](const std::string& id) -> const ScenarioResult* {
    for (const auto& r : results) {
      if (r.id == id) return &r;
    }
    return nullptr;
  };
  std::vector<Claim> out;
  if (const auto* s = get("fig5")) {
    out.push_back(claim_pd_cannot_cope(assess_pd_cannot_cope(*s)));
    out.push_back(claim_five_periods(assess_five_periods(*s)));
  }
  if (const auto* s = get("fig6")) out.push_back(claim_spectrum(assess_spectrum(*s)));
  if (const auto* s = get("fig7")) out.push_back(claim_noise(assess_noise(*s)));
  if (const auto* s = get("fig8")) out.push_back(claim_frequency(assess_frequency(*s)));
  if (const auto* s = get("fig13")) out.push_back(claim_degrade(assess_degrade(*s)));
  if (const auto* s = get("sec4")) out.push_back(claim_rate(assess_rate(*s)));
  return out;
}

std::string claims_json(const std::vector<Claim>& claims) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const Claim& c : claims) {
    j.push_back({{"claim", c.claim},
                 {"scenario", c.scenario},
                 {"measured", c.measured},
                 {"verdict", to_string(c.verdict)},
                 {"why", c.why}});
  }
  return j.dump(2) + "\n";
}

std::string claims_table_text(const std::vector<Claim>& claims) {
  std::size_t w = 5;
  for (const Claim& c : claims) w = std::max(w, c.claim.size());
  std::ostringstream o;
  const auto pad = [](std::string s, std::size_t n) {
    s.resize(std::max(n, s.size()), ' ');
    return s;
  };
  o << pad("claim", w) << "  " << pad("scenario", 8) << "  verdict\n";
  o << std::string(w, '-') << "  " << std::string(8, '-') << "  " << std::string(24, '-') << "\n";
  for (const Claim& c : claims) {
    o << pad(c.claim, w) << "  " << pad(c.scenario, 8) << "  " << to_string(c.verdict) << "\n";
  }
  return o.str();
}

}  // namespace smlc::reproduce
