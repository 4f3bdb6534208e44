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
    case Verdict::kNotTested:
      return "not_tested";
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
      f.Q = cc.smlc.Q;
      f.boundary_layer = cc.smlc.boundary_layer;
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
  f.grows_after_floor = !(f.last_ratio <= 2 * f.min_ratio);
  f.periods_to_1pct = c.metrics.periods_to_1pct;
  f.periods_to_10pct = c.metrics.periods_to_10pct;
  f.steady_rms_um = c.metrics.steady_rms_um.value_or(std::nan(""));
  f.u_rms_a = c.metrics.u_rms_a.value_or(std::nan(""));
  return f;
}

namespace {

std::optional<LearnerFacts> maybe_facts(const RunResult& r, const std::string& name) {
  if (!find_controller(r, name)) return std::nullopt;
  return learner_facts(r, name);
}

std::string law(const LearnerFacts& f) {
  std::string s = "N = " + std::to_string(f.N);
  if (f.lead_samples) s += ", lead " + std::to_string(f.lead_samples);
  s += f.Q > 0 ? ", Q = " + g3(1e3 * f.Q) + " mA" : ", Q = 0";
  if (f.boundary_layer > 0) s += ", phi = " + g3(f.boundary_layer) + " um/s";
  return s;
}

// "floor X % at period p, last Y %" of a learner (per-period RMS relative to PD's).
std::string floor_text(const LearnerFacts& f) {
  return "floor " + pct(f.min_ratio) + " at period " + std::to_string(f.min_period) + ", last " +
         pct(f.last_ratio) + (f.grows_after_floor ? " (grows after its floor)" : "");
}

// Criterion of "eliminated after five periods": below 1 % of PD's from period 5 on, to the end.
bool five_periods(const LearnerFacts& f) {
  return f.status == "ok" && f.periods_to_1pct && *f.periods_to_1pct <= 5;
}

double psd_at_peak(const analysis::Psd& p, double f_min_hz, double& peak_hz) {
  double best = -1;
  peak_hz = std::nan("");
  for (std::size_t i = 0; i < p.frequency_hz.size(); ++i) {
    if (p.frequency_hz[i] > f_min_hz && p.density[i] > best) {
      best = p.density[i];
      peak_hz = p.frequency_hz[i];
    }
  }
  return best;
}

double psd_at(const analysis::Psd& p, double f_hz) {
  for (std::size_t i = 0; i < p.frequency_hz.size(); ++i) {
    if (p.frequency_hz[i] == f_hz) return p.density[i];
  }
  return std::nan("");
}

}  // namespace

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
  for (std::size_t i = 0; i < r.output.controllers.size(); ++i) {
    const auto& c = r.output.controllers[i];
    const auto& cfg = r.output.scenario.controllers[i];
    if (c.learning && cfg.smlc.Q > 0 && cfg.smlc.boundary_layer == 0 && c.metrics.steady_rms_um &&
        *c.metrics.steady_rms_um < a.best_smlc_steady_rms_um) {
      a.best_smlc_steady_rms_um = *c.metrics.steady_rms_um;
      a.best_smlc = c.name;
    }
  }
  if (r.pd_margins) {
    a.pd_crossover_hz = r.pd_margins->crossover_hz;
    a.pd_crossings = static_cast<int>(r.pd_margins->crossings_hz.size());
    a.pd_phase_margin_deg = r.pd_first_crossing_phase_margin_deg;
    a.pd_min_phase_margin_deg = r.pd_phase_margin_deg;
    a.pd_min_phase_margin_hz = r.pd_phase_margin_hz;
  }
  return a;
}

Claim claim_pd_cannot_cope(const PdCopeAssessment& a) {
  Claim c;
  c.claim = "PD cannot cope with the periodic disturbance";
  c.scenario = "fig5";
  c.criterion =
      "PD's per-period RMS does not improve (period 1 within 10 % of the last) and its steady "
      "RMS is at least 10x the best full-law (Q > 0) SMLC's";
  c.measured = "PD steady RMS " + g3(a.pd_steady_rms_um) + " um (60 Hz component " +
               g3(a.pd_60hz_um) + " um), period 1 / last period RMS = " + g3(a.pd_first_over_last) +
               "; best full-law SMLC (" + a.best_smlc + ") " + g3(a.best_smlc_steady_rms_um) +
               " um";
  const bool flat = std::abs(a.pd_first_over_last - 1) < 0.1;
  const bool worse = a.pd_steady_rms_um > 10 * a.best_smlc_steady_rms_um;
  c.verdict = flat && worse ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why = "A linear PD (first 0 dB crossing " + f1(a.pd_crossover_hz) + " Hz, phase margin " +
          f1(a.pd_phase_margin_deg) + " deg there; the smallest over its " +
          std::to_string(a.pd_crossings) + " crossings is " + f1(a.pd_min_phase_margin_deg) +
          " deg at " + f1(a.pd_min_phase_margin_hz) +
          " Hz) only attenuates the disturbance by its loop gain at 60 Hz and its "
          "harmonics; it has no memory of the period, so its error repeats unchanged period "
          "after period.";
  return c;
}

// --------------------------------------------------------- five learning periods (Fig. 5)
FivePeriodsAssessment assess_five_periods(const ScenarioResult& fig5) {
  const RunResult& r = first_run(fig5);
  FivePeriodsAssessment a;
  a.working = learner_facts(r, "smlc");
  a.paper = learner_facts(r, "smlc_paper");
  a.working_q0 = maybe_facts(r, "smlc_q0");
  a.paper_q0 = maybe_facts(r, "smlc_paper_q0");
  a.boundary = maybe_facts(r, "smlc_bl");
  a.lead = maybe_facts(r, "smlc_lead");
  a.pd_steady_rms_um = pd_steady(r);
  if (a.working_q0) {
    const auto diff = [](double x, double y) { return std::sqrt(std::max(0.0, x * x - y * y)); };
    a.chatter_e_rms_um = diff(a.working.steady_rms_um, a.working_q0->steady_rms_um);
    a.chatter_u_rms_a = diff(a.working.u_rms_a, a.working_q0->u_rms_a);
    double top = 0;
    for (double f : r.output.scenario.harmonic_frequencies_hz()) top = std::max(top, f);
    const auto& pq = ctl(r, "smlc").psd;
    const auto& p0 = ctl(r, "smlc_q0").psd;
    (void)psd_at_peak(pq, 1.5 * top, a.chatter_peak_hz);
    a.chatter_peak_over_q0_db =
        10 * std::log10(psd_at(pq, a.chatter_peak_hz) / psd_at(p0, a.chatter_peak_hz));
  }
  return a;
}

Claim claim_five_periods(const FivePeriodsAssessment& a) {
  Claim c;
  c.claim = "repetitive error eliminated after five learning periods";
  c.scenario = "fig5";
  c.criterion =
      "with the paper's full law u = w~ - K s - Q sgn(s) (Q > 0) and a basis the paper allows "
      "(it gives no N for Fig. 5), the per-period RMS error stays below 1 % of PD's from period 5 "
      "or earlier to the end of the run";
  const auto& w = a.working;
  const auto& p = a.paper;
  const auto one = [](const LearnerFacts& f) {
    return f.name + " (" + law(f) + ") below 1 % from " + periods(f.periods_to_1pct) + ", " +
           floor_text(f);
  };
  c.measured = one(w) + "; " + one(p);
  if (a.working_q0) c.measured += "; linear reference " + one(*a.working_q0);
  if (a.boundary) c.measured += "; " + one(*a.boundary);
  if (a.lead) c.measured += "; " + one(*a.lead);
  const bool full_law = five_periods(w) || five_periods(p);
  const bool other = (a.boundary && five_periods(*a.boundary)) ||
                     (a.working_q0 && five_periods(*a.working_q0)) ||
                     (a.lead && five_periods(*a.lead));
  c.verdict = full_law ? Verdict::kHolds
              : other  ? Verdict::kHoldsWithOtherSetting
                       : Verdict::kDoesNotHold;
  c.why = full_law ? "The full law with N = " + std::to_string(five_periods(w) ? w.N : p.N) +
                         " meets it: the learned feedforward converges (predicted factor " +
                         g3(five_periods(w) ? w.factor : p.factor) +
                         " per period for its Q = 0 linearisation) and the switching term's "
                         "chattering stays below 1 % of PD's error."
                   : "With Q = " + g3(1e3 * w.Q) +
                         " mA the sgn(s) term's chattering sets the full law's floor at " +
                         pct(w.min_ratio) + " of PD's, so it gets below 1 % only at " +
                         periods(w.periods_to_1pct) +
                         "; the learning itself converges in time (the Q = 0 reference and the "
                         "boundary layer meet the criterion), and N = 100 diverges (next row).";
  return c;
}

Claim claim_paper_n100(const FivePeriodsAssessment& a) {
  Claim c;
  c.claim = "extra (ours): N = 100, the paper's experimental N, also learns 60 Hz at 100 kHz";
  c.scenario = "fig5";
  c.criterion =
      "the predicted factor of N = 100 (Q = 0 linearisation) is below 1 and the full-law run's "
      "error does not grow after its floor";
  const auto& p = a.paper;
  c.measured =
      p.name + " (" + law(p) + "): predicted factor " + g3(p.factor) + ", " + floor_text(p) +
      (a.paper_q0
           ? "; " + a.paper_q0->name + " (" + law(*a.paper_q0) + "): " + floor_text(*a.paper_q0)
           : "");
  c.verdict = converges(p) && !p.grows_after_floor ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why = "With N = " + std::to_string(p.N) + " the basis carries content up to " +
          g3(p.basis_content_hz) + " Hz, beyond the " + g3(p.phase_limit_hz) +
          " Hz where the map w~ -> K s leaves +-90 deg, so the gradient law diverges slowly "
          "after looking converged; N = " +
          std::to_string(a.working.N) + " (content " + g3(a.working.basis_content_hz) +
          " Hz) converges" +
          (a.lead ? ", and a " + std::to_string(a.lead->lead_samples) +
                        "-sample phase lead (beyond the paper) rescues N = " +
                        std::to_string(a.lead->N) + " (factor " + g3(a.lead->factor) + ")"
                  : "") +
          ".";
  return c;
}

Claim claim_chattering(const FivePeriodsAssessment& a) {
  Claim c;
  c.claim = "extra (ours): the switching term Q sgn(s) costs nothing once learned";
  c.scenario = "fig5";
  c.criterion =
      "the chattering, sqrt(RMS(full law)^2 - RMS(Q = 0)^2) of the error over the steady window "
      "(same N, K_L), is below 1 % of PD's steady RMS";
  c.measured = "Q = " + g3(1e3 * a.working.Q) + " mA, N = " + std::to_string(a.working.N) +
               ": chattering " + g3(a.chatter_e_rms_um) + " um RMS in e (" +
               pct(a.chatter_e_rms_um / a.pd_steady_rms_um) + " of PD's " + g3(a.pd_steady_rms_um) +
               " um) and " + g3(1e3 * a.chatter_u_rms_a) +
               " mA RMS in u; the error's spectrum peaks at " + g3(a.chatter_peak_hz) + " Hz, " +
               f1(a.chatter_peak_over_q0_db) + " dB above the Q = 0 run's there";
  const bool small = a.chatter_e_rms_um < 0.01 * a.pd_steady_rms_um;
  c.verdict = small ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why = std::string(
              "In discrete time with the 88 us delay, sgn(s) cannot hold s = 0: it switches every "
              "few samples and the loop answers near its phase crossover (where the gain margin is "
              "taken), whatever the learning leaves, so the chattering does not shrink as the "
              "feedforward converges; it grows with Q. ") +
          (small ? "At this Q it is just inside the criterion, but it is " +
                       g3(a.working_q0 ? a.chatter_e_rms_um / a.working_q0->steady_rms_um : kInf) +
                       " times the Q = 0 floor and sets the full law's floor."
                 : "At this Q it exceeds 1 % of PD's error.");
  return c;
}

Claim claim_boundary_layer(const FivePeriodsAssessment& a) {
  Claim c;
  c.claim = "extra (ours): a boundary layer sat(s/phi) removes the chattering";
  c.scenario = "fig5";
  c.criterion =
      "the boundary-layer run (same Q, N, K_L) keeps the per-period RMS below 1 % of PD's from "
      "period 5 or earlier, and its steady RMS is below the sgn(s) run's";
  if (!a.boundary) {
    c.measured = "no smlc_bl controller in fig5";
    c.verdict = Verdict::kNotTested;
    return c;
  }
  const auto& b = *a.boundary;
  c.measured = b.name + " (" + law(b) + "): steady RMS " + g3(b.steady_rms_um) + " um against " +
               g3(a.working.steady_rms_um) + " um with sgn(s) and " +
               (a.working_q0 ? g3(a.working_q0->steady_rms_um) : std::string("n/a")) +
               " um with Q = 0; below 1 % from " + periods(b.periods_to_1pct);
  c.verdict = five_periods(b) && b.steady_rms_um < a.working.steady_rms_um ? Verdict::kHolds
                                                                           : Verdict::kDoesNotHold;
  c.why =
      "Inside |s| < phi the switching term is the linear gain Q/phi (here K/4, 1.9 dB of the "
      "PD's 7.9 dB gain margin), so the loop stays linear near the sliding surface; outside "
      "it is the paper's Q sgn(s).";
  return c;
}

// ------------------------------------------------------------------ spectrum (Fig. 6)
SpectrumAssessment assess_spectrum(const ScenarioResult& fig6) {
  const RunResult& r = first_run(fig6);
  SpectrumAssessment a;
  const double f0 = r.output.scenario.disturbance.f0_hz;
  const auto& pd = ctl(r, "pd");
  a.pd_60hz_um = harmonic(pd, f0);
  for (std::size_t i = 0; i < r.output.controllers.size(); ++i) {
    const auto& c = r.output.controllers[i];
    const auto& cfg = r.output.scenario.controllers[i];
    if (!c.learning || cfg.smlc.Q <= 0 || cfg.smlc.boundary_layer > 0) continue;
    SpectrumRow row;
    row.name = c.name;
    row.status = sim::to_string(c.status);
    const bool ok = c.status == sim::RunStatus::kOk;
    row.f0_db = ok ? db(harmonic(c, f0) / a.pd_60hz_um) : std::nan("");
    row.worst_harmonic_db = ok ? -kInf : std::nan("");
    for (double f : r.output.scenario.harmonic_frequencies_hz()) {
      if (f == 0 || !ok) continue;
      row.worst_harmonic_db = std::max(row.worst_harmonic_db, db(harmonic(c, f) / harmonic(pd, f)));
    }
    row.steady_over_pd = c.metrics.steady_rms_um ? *c.metrics.steady_rms_um / pd_steady(r) : kInf;
    a.full_law.push_back(row);
  }
  return a;
}

Claim claim_spectrum(const SpectrumAssessment& a) {
  Claim c;
  c.claim = "60 Hz component removed from the spectrum";
  c.scenario = "fig6";
  c.criterion =
      "a full-law (Q > 0) SMLC's 60 Hz error component after convergence (steady window) is at "
      "least 40 dB (a factor 100) below PD's";
  c.measured = "60 Hz component relative to PD's (" + g3(a.pd_60hz_um) + " um):";
  bool any = false;
  std::string who;
  for (const SpectrumRow& r : a.full_law) {
    c.measured += " " + r.name + " " +
                  (std::isfinite(r.f0_db) ? f1(r.f0_db) + " dB" : "n/a (" + r.status + ")") + ";";
    if (std::isfinite(r.f0_db) && r.f0_db <= -40) {
      any = true;
      who += (who.empty() ? "" : " and ") + r.name;
    }
  }
  c.measured.pop_back();
  c.verdict = any ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why = any ? "The learned feedforward of " + who +
                    " cancels the disturbance at 60 Hz (the paper's claim is about 60 Hz only; "
                    "the other harmonics and the total error are the next row)."
              : "No full-law setting removes 60 Hz by 40 dB.";
  return c;
}

Claim claim_spectrum_all_harmonics(const SpectrumAssessment& a) {
  Claim c;
  c.claim = "extra (ours): every disturbance harmonic removed, total error below PD's";
  c.scenario = "fig6";
  c.criterion =
      "for a full-law SMLC, every harmonic of Eq. (23) (60, 120, 240 Hz) at least 40 dB below "
      "PD's and the total steady RMS below PD's";
  bool any = false;
  for (const SpectrumRow& r : a.full_law) {
    c.measured += (c.measured.empty() ? "" : "; ") + r.name + ": least attenuated harmonic " +
                  (std::isfinite(r.worst_harmonic_db) ? f1(r.worst_harmonic_db) + " dB"
                                                      : "n/a (" + r.status + ")") +
                  ", total " + g3(r.steady_over_pd) + " x PD's";
    if (std::isfinite(r.worst_harmonic_db) && r.worst_harmonic_db <= -40 && r.steady_over_pd < 1)
      any = true;
  }
  c.verdict = any ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      "The converging setting (N = 25) removes every harmonic and its total is set by the "
      "chattering of sgn(s); N = 100 is diverging at frequencies above its phase limit, so "
      "its total error exceeds PD's by the end of the run even where 60 Hz is small.";
  return c;
}

// --------------------------------------------------------------------- noise (Fig. 7)
namespace {

// Per learning period RMS of x (every sample) over `pd`.
std::vector<double> per_period_ratio(const std::vector<double>& x, const scenario::Scenario& s,
                                     double pd) {
  std::vector<double> out;
  const auto n = static_cast<std::int64_t>(x.size());
  for (std::int64_t j = 0;; ++j) {
    const std::int64_t i0 = sim::period_start_tick(s.sample_rate_hz, s.period_s(), j);
    const std::int64_t i1 = sim::period_start_tick(s.sample_rate_hz, s.period_s(), j + 1);
    if (i1 > n || i1 <= i0) break;
    double sq = 0;
    for (std::int64_t i = i0; i < i1; ++i) {
      sq += x[static_cast<std::size_t>(i)] * x[static_cast<std::size_t>(i)];
    }
    out.push_back(std::sqrt(sq / static_cast<double>(i1 - i0)) / pd);
  }
  return out;
}

const std::vector<double>& full_e(const RunResult& r, const std::string& name) {
  const auto it = r.full_error_um.find(name);
  if (it == r.full_error_um.end()) {
    throw std::invalid_argument(r.name + ": no full-rate error of " + name + " (needs_full_error)");
  }
  return it->second;
}

void repetitive(const RunResult& noisy, const RunResult& only, const RunResult& clean,
                const std::string& name, double pd, std::vector<double>& with_noise,
                std::vector<double>& without) {
  const auto& en = full_e(noisy, name);
  const auto& eo = full_e(only, name);
  const auto& ec = full_e(clean, name);
  const std::size_t n = std::min({en.size(), eo.size(), ec.size()});
  std::vector<double> rep(n);
  for (std::size_t i = 0; i < n; ++i) rep[i] = en[i] - eo[i];
  with_noise = per_period_ratio(rep, noisy.output.scenario, pd);
  without =
      per_period_ratio(std::vector<double>(ec.begin(), ec.begin() + static_cast<std::ptrdiff_t>(n)),
                       clean.output.scenario, pd);
}

}  // namespace

NoiseAssessment assess_noise(const ScenarioResult& fig7) {
  NoiseAssessment a;
  const RunResult& noisy = run_named(fig7, "noise");
  const RunResult& clean = run_named(fig7, "no_noise");
  const RunResult& only = run_named(fig7, "noise_only");
  a.input_noise_std_a = noisy.output.scenario.disturbance.input_noise_std_a;
  a.measurement_noise_std_um = noisy.output.scenario.sensor.noise_std_um;
  const double pd = pd_steady(clean);
  repetitive(noisy, only, clean, "smlc", pd, a.repetitive_noise, a.repetitive_clean);
  a.periods_to_1pct_noise = first_staying_below(a.repetitive_noise, 0.01);
  a.periods_to_1pct_clean = first_staying_below(a.repetitive_clean, 0.01);
  if (find_controller(noisy, "smlc_q0")) {
    repetitive(noisy, only, clean, "smlc_q0", pd, a.repetitive_noise_q0, a.repetitive_clean_q0);
    a.periods_to_1pct_noise_q0 = first_staying_below(a.repetitive_noise_q0, 0.01);
    a.periods_to_1pct_clean_q0 = first_staying_below(a.repetitive_clean_q0, 0.01);
    const auto& q0 = ctl(noisy, "smlc_q0").metrics;
    a.total_rms_q0_um = q0.steady_rms_um.value_or(std::nan(""));
    a.nrpe_3sigma_q0_um = q0.nrpe_3sigma_um.value_or(std::nan(""));
  }
  const auto& pdn = ctl(noisy, "pd").metrics;
  const auto& smn = ctl(noisy, "smlc").metrics;
  a.total_rms_pd_um = pdn.steady_rms_um.value_or(std::nan(""));
  a.total_rms_smlc_um = smn.steady_rms_um.value_or(std::nan(""));
  a.rpe_pp_pd_um = pdn.rpe_peak_to_peak_um.value_or(std::nan(""));
  a.rpe_pp_smlc_um = smn.rpe_peak_to_peak_um.value_or(std::nan(""));
  a.nrpe_3sigma_pd_um = pdn.nrpe_3sigma_um.value_or(std::nan(""));
  a.nrpe_3sigma_smlc_um = smn.nrpe_3sigma_um.value_or(std::nan(""));
  a.pd_u_rms_a = pdn.u_rms_a.value_or(std::nan(""));
  return a;
}

Claim claim_noise(const NoiseAssessment& a) {
  Claim c;
  c.claim = "robust in the presence of white noise";
  c.scenario = "fig7";
  c.criterion =
      "with the noise, the full-law SMLC's total steady RMS error and its repeatable part (RPE "
      "peak-to-peak, synchronous average over the last half) are below PD's, and its NRPE 3 "
      "sigma is at most 10 % above PD's (what Fig. 7 shows: SMLC's error against PD's)";
  c.measured = "sigma_u = " + g3(1e3 * a.input_noise_std_a) +
               " mA, sigma_y = " + g3(a.measurement_noise_std_um) + " um: total steady RMS smlc " +
               g3(a.total_rms_smlc_um) + " um vs PD " + g3(a.total_rms_pd_um) + " um; RPE p-p " +
               g3(a.rpe_pp_smlc_um) + " um vs PD " + g3(a.rpe_pp_pd_um) + " um; NRPE 3 sigma " +
               g3(a.nrpe_3sigma_smlc_um) + " um vs PD " + g3(a.nrpe_3sigma_pd_um) + " um (" +
               (a.nrpe_3sigma_smlc_um >= a.nrpe_3sigma_pd_um ? "+" : "") +
               pct(a.nrpe_3sigma_smlc_um / a.nrpe_3sigma_pd_um - 1) +
               "); linear reference (Q = "
               "0) total " +
               g3(a.total_rms_q0_um) + " um, NRPE 3 sigma " + g3(a.nrpe_3sigma_q0_um) +
               " um; PD current " + g3(a.pd_u_rms_a) + " A RMS";
  const bool total = a.total_rms_smlc_um < a.total_rms_pd_um;
  const bool rpe = a.rpe_pp_smlc_um < a.rpe_pp_pd_um;
  const bool nrpe = a.nrpe_3sigma_smlc_um <= 1.1 * a.nrpe_3sigma_pd_um;
  c.verdict = total && rpe && nrpe ? Verdict::kHolds : Verdict::kDoesNotHold;
  std::string failed;
  if (!total) failed += "its total error is above PD's";
  if (!rpe) failed += std::string(failed.empty() ? "" : "; ") + "its RPE is above PD's";
  if (!nrpe) failed += std::string(failed.empty() ? "" : "; ") + "its NRPE is amplified";
  c.why = total && rpe && nrpe
              ? "Learning removes the repeatable error and leaves the non-repeatable part "
                "nearly as the PD does."
              : "Measured against the PD with the same noise, " + failed +
                    ": at this noise level the repeatable error PD leaves is small beside the "
                    "noise, and the learned coefficients and the switching term pick up noise "
                    "that the PD does not have; the PD current is far beyond a real VCM's.";
  return c;
}

Claim claim_noise_convergence(const NoiseAssessment& a) {
  Claim c;
  c.claim = "the repetitive-error convergence is not degraded by the noise";
  c.scenario = "fig7";
  c.criterion =
      "the error the disturbance adds with the noise present, e(noise) - e(same noise alone), "
      "per period from every sample, stays below 1 % of PD's error from the same period as "
      "the run without noise does, for the full-law SMLC";
  const auto p = [](const std::optional<int>& x) { return periods(x); };
  c.measured = "smlc (Q > 0): below 1 % with noise from " + p(a.periods_to_1pct_noise) +
               ", without noise from " + p(a.periods_to_1pct_clean) +
               (a.repetitive_noise.empty()
                    ? std::string()
                    : " (last period " + pct(a.repetitive_noise.back()) + " with noise, " +
                          pct(a.repetitive_clean.back()) + " without)") +
               "; smlc_q0 (Q = 0, where the difference is exactly the repeatable part): " +
               p(a.periods_to_1pct_noise_q0) + " and " + p(a.periods_to_1pct_clean_q0);
  const bool same = a.periods_to_1pct_noise && a.periods_to_1pct_clean &&
                    *a.periods_to_1pct_noise <= *a.periods_to_1pct_clean;
  c.verdict = same ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why = same ? "With the noise, the sign of s is set by the noise most of the time, so the "
                 "switching term acts alike in the two noisy runs and cancels in their "
                 "difference: what the disturbance adds falls below 1 % as fast as in the Q = 0 "
                 "reference (where superposition makes it exact), while without noise the "
                 "full law's own chattering keeps it near 1 % longer."
               : "With Q > 0 the loop is not linear: the noise sets the sign of s most of the "
                 "time, so sgn(s) no longer acts on the repeatable error alone and the "
                 "disturbance's part converges differently with noise; with Q = 0 "
                 "superposition holds and the two agree.";
  return c;
}

// ------------------------------------------------------------ frequency (Fig. 8, 1 kHz)
namespace {

// Criterion C8 for one setting (`pick` selects its facts from a row).
bool c8(const std::vector<FrequencyRow>& rows, const LearnerFacts& (*pick)(const FrequencyRow&),
        bool& all_converge) {
  all_converge = !rows.empty();
  double prev = 0;
  bool ordered = true;
  for (const FrequencyRow& r : rows) {
    const LearnerFacts& f = pick(r);
    if (f.status != "ok" || !(f.min_ratio < 0.1) || f.grows_after_floor || !f.periods_to_10pct) {
      all_converge = false;
      continue;
    }
    const double p = *f.periods_to_10pct;
    if (p < prev) ordered = false;
    prev = p;
  }
  return all_converge && ordered;
}
const LearnerFacts& pick_paper(const FrequencyRow& r) { return r.paper; }

// Why a setting fails C8, in words ("meets it" when it does not fail).
std::string c8_failure(const std::vector<FrequencyRow>& rows,
                       const LearnerFacts& (*pick)(const FrequencyRow&)) {
  std::string floors, order;
  double prev = 0;
  double prev_f = 0;
  for (const FrequencyRow& r : rows) {
    const LearnerFacts& f = pick(r);
    if (f.status != "ok" || !(f.min_ratio < 0.1) || f.grows_after_floor || !f.periods_to_10pct) {
      floors += (floors.empty() ? "" : ", ") + g3(r.f0_hz) + " Hz";
      continue;
    }
    if (*f.periods_to_10pct < prev) {
      order += (order.empty() ? "" : ", ") + g3(r.f0_hz) + " Hz converges sooner than " +
               g3(prev_f) + " Hz";
    }
    prev = *f.periods_to_10pct;
    prev_f = r.f0_hz;
  }
  std::string out;
  if (!floors.empty()) out = "no floor below 10 % without growth at " + floors;
  if (!order.empty()) out += (out.empty() ? "" : "; ") + order;
  return out.empty() ? "it meets it" : out;
}
const LearnerFacts& pick_working(const FrequencyRow& r) { return r.working; }

}  // namespace

FrequencyAssessment assess_frequency(const ScenarioResult& fig8) {
  FrequencyAssessment a;
  for (const RunResult& r : fig8.runs) {
    FrequencyRow row;
    row.f0_hz = r.output.scenario.disturbance.f0_hz;
    row.paper = learner_facts(r, "smlc_paper");
    row.working = learner_facts(r, "smlc");
    row.paper_q0 = maybe_facts(r, "smlc_paper_q0");
    row.working_q0 = maybe_facts(r, "smlc_q0");
    row.pd_steady_rms_um = pd_steady(r);
    const auto& pd = ctl(r, "pd");
    const auto& w = ctl(r, "smlc");
    for (double f : r.output.scenario.harmonic_frequencies_hz()) {
      if (f == 0) continue;
      const double q = harmonic(w, f) / harmonic(pd, f);
      if (q > row.working_worst_harmonic_ratio) {
        row.working_worst_harmonic_ratio = q;
        row.working_worst_harmonic_hz = f;
      }
    }
    a.rows.push_back(row);
  }
  std::sort(a.rows.begin(), a.rows.end(),
            [](const FrequencyRow& x, const FrequencyRow& y) { return x.f0_hz < y.f0_hz; });
  a.paper_meets = c8(a.rows, pick_paper, a.paper_all_converge);
  a.working_meets = c8(a.rows, pick_working, a.working_all_converge);
  return a;
}

Claim claim_frequency(const FrequencyAssessment& a) {
  Claim c;
  c.claim = "the lower the disturbance frequency, the faster the convergence";
  c.scenario = "fig8";
  c.criterion =
      "for one setting of the full law across the fundamentals: at every f0 the per-period "
      "error reaches a floor below 10 % of PD's and does not grow after it (last period at "
      "most twice the floor), and the period from which it stays below 10 % does not decrease "
      "as f0 rises";
  std::string p, w;
  const auto row_text = [](const FrequencyRow& r, const LearnerFacts& f) {
    return g3(r.f0_hz) + " Hz: " + floor_text(f) + ", below 10 % from " +
           periods(f.periods_to_10pct);
  };
  for (const FrequencyRow& r : a.rows) {
    p += (p.empty() ? "" : "; ") + row_text(r, r.paper);
    w += (w.empty() ? "" : "; ") + row_text(r, r.working);
  }
  std::string q0;
  for (const FrequencyRow& r : a.rows) {
    if (!r.paper_q0) continue;
    q0 += (q0.empty() ? "" : "; ") + g3(r.f0_hz) + " Hz: " + floor_text(*r.paper_q0);
  }
  c.measured = "fixed KL (smlc_paper, N = 100 or T/dt): " + p +
               ". Tuned per frequency (smlc): " + w +
               (q0.empty() ? "" : ". Fixed KL with Q = 0 (smlc_paper_q0): " + q0);
  c.verdict = a.paper_meets     ? Verdict::kHolds
              : a.working_meets ? Verdict::kHoldsWithOtherSetting
                                : Verdict::kDoesNotHold;
  std::string factors;
  for (const FrequencyRow& r : a.rows) {
    factors += (factors.empty() ? "" : ", ") + g3(r.f0_hz) + " Hz " + g3(r.paper.factor);
  }
  c.why =
      "With one fixed KL the natural gain KL h/K falls as 1/f0 up to 10 Hz (h = T/N with "
      "N = 100) and stays at 0.1 above (N = T/dt, h = dt), and the basis content N f0/2 passes "
      "the ~" +
      g3(a.rows.empty() ? 0 : a.rows.front().paper.phase_limit_hz) +
      " Hz phase limit of the 1 kHz loop above ~1.6 Hz: the predicted factors per period (Q = 0) "
      "are " +
      factors +
      ": with Q = 0 the fixed-KL error above 1 Hz reaches a floor and then grows. The full law "
      "with the fixed KL fails the criterion: " +
      c8_failure(a.rows, pick_paper) +
      ". The tuned setting "
      "(smaller N, 2-sample lead, natural gain 2) has factors below 1 at every f0" +
      (a.working_all_converge ? "" : ", but its error does not reach 10 % of PD's at every f0") +
      ".";
  return c;
}

Claim claim_frequency_harmonics(const FrequencyAssessment& a) {
  Claim c;
  c.claim = "extra (ours): the tuned 1 kHz setting reduces every disturbance harmonic";
  c.scenario = "fig8";
  c.criterion =
      "at every f0 the tuned full-law SMLC's component at each harmonic of Eq. (23) (f0, 2 f0, "
      "4 f0) is below PD's";
  bool all = !a.rows.empty();
  for (const FrequencyRow& r : a.rows) {
    c.measured += (c.measured.empty() ? "" : "; ") + g3(r.f0_hz) +
                  " Hz (N = " + std::to_string(r.working.N) + "): largest " +
                  g3(r.working_worst_harmonic_ratio) + " x PD's at " +
                  g3(r.working_worst_harmonic_hz) + " Hz";
    if (!(r.working_worst_harmonic_ratio < 1)) all = false;
  }
  c.verdict = all ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      "N hats over a period represent harmonics only up to about N/2 per period: with N = 8 "
      "the 4th harmonic (4/T) is at that edge, and the 2-sample lead leaves the loop's phase "
      "there outside what the gradient law corrects, so it is amplified rather than removed.";
  return c;
}

// ---------------------------------------------------------------- experiment (Fig. 12)
ExperimentAssessment assess_experiment(const ScenarioResult& fig12) {
  ExperimentAssessment a;
  for (const RunResult& r : fig12.runs) {
    ExperimentRow row;
    row.run = r.name;
    row.io_delay_samples = r.output.scenario.sensor.delay_samples;
    row.paper = learner_facts(r, "smlc_paper");
    row.paper_q0 = maybe_facts(r, "smlc_paper_q0");
    row.pd_steady_rms_um = pd_steady(r);
    row.pd_phase_margin_deg = r.pd_phase_margin_deg;
    row.pd_gain_margin_db = r.pd_margins ? r.pd_margins->gain_margin_db : std::nan("");
    a.rows.push_back(row);
  }
  std::sort(a.rows.begin(), a.rows.end(), [](const ExperimentRow& x, const ExperimentRow& y) {
    return x.io_delay_samples < y.io_delay_samples;
  });
  return a;
}

Claim claim_experiment(const ExperimentAssessment& a) {
  Claim c;
  c.claim = "with a 1 Hz disturbance the SMLC outperforms the PD (experiment)";
  c.scenario = "fig12";
  c.criterion =
      "for every assumed I/O delay, the full-law SMLC's steady RMS error is below PD's and its "
      "error does not grow after its floor";
  bool all = !a.rows.empty();
  for (const ExperimentRow& r : a.rows) {
    c.measured += (c.measured.empty() ? "" : "; ") + std::string("I/O delay ") +
                  std::to_string(r.io_delay_samples) + " ms (PD phase margin " +
                  f1(r.pd_phase_margin_deg) + " deg, gain margin " + f1(r.pd_gain_margin_db) +
                  " dB): steady RMS " + g3(r.paper.steady_rms_um) + " um vs PD " +
                  g3(r.pd_steady_rms_um) + " um, " + floor_text(r.paper);
    if (!(r.paper.steady_rms_um < r.pd_steady_rms_um) || r.paper.grows_after_floor) all = false;
  }
  c.verdict = all ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      "At 1 Hz, N = 100 puts basis content at 50 Hz, inside the 1 kHz loop's phase limit, "
      "so the fixed-KL learning converges whatever the assumed I/O delay; the 0.1 um "
      "encoder and the switching term set its floor.";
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
  // C13: strictly increasing last-period ratio with f0 (ascending), at least two frequencies.
  const auto increasing = [&](int delay) {
    double prev = -1;
    int n = 0;
    for (const DegradeRow& r : a.rows) {
      if (r.io_delay_samples != delay) continue;
      if (!(r.paper.last_ratio > prev)) return false;
      prev = r.paper.last_ratio;
      ++n;
    }
    return n >= 2;
  };
  a.degrades_no_delay = increasing(0);
  a.degrades_with_delay = increasing(1);
  return a;
}

Claim claim_degrade(const DegradeAssessment& a, int io_delay_samples) {
  Claim c;
  c.claim = std::string(
                "at 1 kHz the learning with a fixed KL degrades with disturbance "
                "frequency (") +
            (io_delay_samples == 0 ? "no I/O delay" : "1 ms I/O delay") + ")";
  c.scenario = "fig13";
  c.criterion =
      "the same for every assumed I/O delay: the full-law SMLC's error relative to PD's over "
      "the last period rises strictly from 1 to 5 to 10 Hz";
  std::size_t n = 0;
  for (const DegradeRow& r : a.rows) {
    if (r.io_delay_samples != io_delay_samples) continue;
    c.measured += (c.measured.empty() ? "" : ", ") + g3(r.f0_hz) + " Hz " +
                  pct(r.paper.last_ratio) + " (floor " + pct(r.paper.min_ratio) + ", factor " +
                  g3(r.paper.factor) + ")";
    n = r.paper.ratio_to_pd.size();
  }
  c.measured =
      "last of " + std::to_string(n) + " periods, N = 100, fixed KL, 0.1 um encoder: " + c.measured;
  const bool ok = io_delay_samples == 0 ? a.degrades_no_delay : a.degrades_with_delay;
  c.verdict = ok ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      std::string(
          "With a fixed KL the natural gain KL h/K falls as 1/f0, and N = 100 puts basis "
          "content (N f0/2) above the 1 kHz loop's phase limit for every f0 above ~1.6 Hz, so "
          "5 and 10 Hz diverge slowly (factor > 1) after a floor") +
      (ok ? "; the error at the end of the run orders with f0."
          : "; the I/O delay lowers the phase limit and changes the rates at which they "
            "diverge, so after 30 periods 5 Hz is worse than 10 Hz: the order is not monotone.");
  return c;
}

// ---------------------------------------------------------------- rate (Section 4)
namespace {

std::vector<LearnerFacts> n100_grid(const RunResult& r) {
  std::vector<LearnerFacts> out;
  for (const auto& c : r.output.scenario.controllers) {
    if (c.learning && c.smlc.N == 100 && c.smlc.lead_samples == 0) {
      out.push_back(learner_facts(r, c.name));
    }
  }
  return out;
}

// Learns: predicted to converge and below 10 % of PD's at the end.
bool learns(const LearnerFacts& f) { return converges(f) && f.last_ratio < 0.1; }

std::string grid_text(const std::vector<LearnerFacts>& g) {
  double lo = kInf, hi = -kInf;
  int n = 0;
  for (const auto& f : g) {
    lo = std::min(lo, f.factor);
    hi = std::max(hi, f.factor);
    n += learns(f);
  }
  return std::to_string(n) + " of " + std::to_string(g.size()) +
         " N = 100 settings learn (predicted factors " + g3(lo) + " to " + g3(hi) + ")";
}

}  // namespace

RateAssessment assess_rate(const ScenarioResult& sec4) {
  RateAssessment a;
  const RunResult& r20 = run_named(sec4, "fs_20khz");
  const RunResult& r10 = run_named(sec4, "fs_10khz");
  const RunResult* r11 = find_run(sec4, "fs_11khz");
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
  a.grid_20k = n100_grid(r20);
  a.grid_10k = n100_grid(r10);
  if (r11) {
    a.implementable_11k = ok(*r11);
    a.refusal_11k = r11->refused_without_allow.value_or("");
    a.paper_11k = learner_facts(*r11, "smlc_paper");
    a.working_11k = learner_facts(*r11, "smlc");
    a.grid_11k = n100_grid(*r11);
    a.pd_phase_margin_11k_deg = r11->pd_phase_margin_deg;
    a.pd_gain_margin_11k_db = r11->pd_margins ? r11->pd_margins->gain_margin_db : std::nan("");
  }
  return a;
}

namespace {
std::string conv(const LearnerFacts& f) {
  return std::string(converges(f) ? "converges" : "diverges") + " (factor " + g3(f.factor) +
         ", error " + pct(f.last_ratio) + " of PD's at the end)";
}
}  // namespace

Claim claim_rate_implementable(const RateAssessment& a) {
  Claim c;
  c.claim = "N = 100 at 200 Hz is implementable (d >= 2 dt) only from 20 kHz";
  c.scenario = "sec4";
  c.criterion =
      "d = 2T/N >= 2 dt holds at 20 kHz and fails at 10 kHz, and validation refuses the 10 kHz "
      "run without allow_undersampled_basis";
  c.measured = "d = 2T/N = " + g3(a.support_s * 1e3) + " ms: d >= 2 dt " +
               (a.implementable_20k ? "holds" : "fails") + " at 20 kHz and " +
               (a.implementable_10k ? "holds" : "fails") + " at 10 kHz (validation " +
               (a.refusal_10k.empty() ? "accepts it" : "refuses it") + ")";
  c.verdict = a.implementable_20k && !a.implementable_10k && !a.refusal_10k.empty()
                  ? Verdict::kHolds
                  : Verdict::kDoesNotHold;
  c.why =
      "Eq. (14) with T = 5 ms and N = 100 gives d = 0.1 ms; two samples per support need "
      "dt <= 0.05 ms.";
  return c;
}

Claim claim_rate_sufficient(const RateAssessment& a) {
  Claim c;
  c.claim =
      "at 20 kHz N = 100 learns the 200 Hz disturbance (what the sampling-rate argument "
      "implies)";
  c.scenario = "sec4";
  c.criterion =
      "some N = 100 setting of the grid (sp = 0, 1.5 h, 2 h; KL h/K = 0.1, 1, 3; and the "
      "paper-like sp = 2 h, KL = 0.1) is predicted to converge and ends below 10 % of PD's "
      "error at 20 kHz";
  int n = 0;
  for (const auto& f : a.grid_20k) n += learns(f);
  c.measured = "20 kHz: " + grid_text(a.grid_20k) + "; smlc_paper " + conv(a.paper_20k) +
               "; 10 kHz: " + grid_text(a.grid_10k);
  c.verdict = n > 0 ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      "20 kHz makes N = 100 implementable, but not learnable: the basis content N f0/2 = "
      "10 kHz is far above the " +
      g3(a.paper_20k.phase_limit_hz) +
      " Hz phase limit of w~ -> K s, whatever the gain or the kernel span.";
  return c;
}

Claim claim_rate_remedy(const RateAssessment& a) {
  Claim c;
  c.claim = "extra (ours): a remedy outside the paper learns 200 Hz at 10 kHz";
  c.scenario = "sec4";
  c.criterion =
      "N = 10 with a 0.3 ms phase lead is predicted to converge and ends below 1 % of PD's "
      "error at 10 kHz";
  c.measured = "N = 10, lead 0.3 ms: " + conv(a.working_10k) + " at 10 kHz and " +
               conv(a.working_20k) + " at 20 kHz";
  c.verdict = converges(a.working_10k) && a.working_10k.last_ratio < 0.01 ? Verdict::kHolds
                                                                          : Verdict::kDoesNotHold;
  c.why =
      "Ten hats carry content up to 1 kHz, inside the phase limit once the update is "
      "paired with the regressor of 0.3 ms earlier (DESIGN.md section 3); so the rate the "
      "paper asks for is not necessary with this remedy (which the paper does not have).";
  return c;
}

Claim claim_rate_table1(const RateAssessment& a) {
  Claim c;
  c.claim = "at Table 1's own 11 kHz, N = 100 at 200 Hz is neither implementable nor learnable";
  c.scenario = "sec4";
  c.criterion =
      "with the model exactly as identified (T_d includes the 11 kHz ZOH half sample: "
      "delay_convention = transport), d >= 2 dt fails and no N = 100 setting of the grid learns "
      "(predicted to converge and ending below 10 % of PD's)";
  if (!a.paper_11k) {
    c.measured = "no fs_11khz run in sec4";
    c.verdict = Verdict::kNotTested;
    return c;
  }
  int n = 0;
  for (const auto& f : a.grid_11k) n += learns(f);
  c.measured = "11 kHz (PD phase margin " + f1(a.pd_phase_margin_11k_deg) + " deg, gain margin " +
               f1(a.pd_gain_margin_11k_db) + " dB): d = " + g3(a.support_s * 11e3) +
               " dt, d >= 2 dt " + (a.implementable_11k ? "holds" : "fails") + " (validation " +
               (a.refusal_11k.empty() ? "accepts it" : "refuses it") + "); " +
               grid_text(a.grid_11k) + "; N = 10 with lead " + conv(*a.working_11k);
  c.verdict = !a.implementable_11k && n == 0 ? Verdict::kHolds : Verdict::kDoesNotHold;
  c.why =
      "The paper's own rate sits between 10 and 20 kHz: the arithmetic refuses N = 100 "
      "there, and the phase limit would refuse it at any rate; the remedy row's setting "
      "learns here too.";
  return c;
}

Claim claim_fourier_basis() {
  Claim c;
  c.claim = "a Fourier-series basis [4] may approximate the input better at a low sampling rate";
  c.scenario = "sec4";
  c.criterion =
      "the same law with z_i the sin/cos of the first H harmonics learns 200 Hz at 10 kHz where "
      "N = 100 hats do not";
  c.measured =
      "not run: smlc has no Fourier basis yet; issue 14 plans it as the gain key basis = "
      "\"fourier\" (DESIGN.md section 6)";
  c.verdict = Verdict::kNotTested;
  c.why =
      "A Fourier basis has global support: every coefficient is updated at every sample "
      "(2H per step instead of the ~4 hats of the kernel's window), which is the computation "
      "time the paper mentions; its content stops at H/T by construction, so H below the "
      "phase limit times T would avoid the divergence of N = 100 without a lead.";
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
    const FivePeriodsAssessment a = assess_five_periods(*s);
    out.push_back(claim_five_periods(a));
    out.push_back(claim_paper_n100(a));
    out.push_back(claim_chattering(a));
    out.push_back(claim_boundary_layer(a));
  }
  if (const auto* s = get("fig6")) {
    const SpectrumAssessment a = assess_spectrum(*s);
    out.push_back(claim_spectrum(a));
    out.push_back(claim_spectrum_all_harmonics(a));
  }
  if (const auto* s = get("fig7")) {
    const NoiseAssessment a = assess_noise(*s);
    out.push_back(claim_noise(a));
    out.push_back(claim_noise_convergence(a));
  }
  if (const auto* s = get("fig8")) {
    const FrequencyAssessment a = assess_frequency(*s);
    out.push_back(claim_frequency(a));
    out.push_back(claim_frequency_harmonics(a));
  }
  if (const auto* s = get("fig12")) out.push_back(claim_experiment(assess_experiment(*s)));
  if (const auto* s = get("fig13")) {
    const DegradeAssessment a = assess_degrade(*s);
    out.push_back(claim_degrade(a, 0));
    out.push_back(claim_degrade(a, 1));
  }
  if (const auto* s = get("sec4")) {
    const RateAssessment a = assess_rate(*s);
    out.push_back(claim_rate_implementable(a));
    out.push_back(claim_rate_sufficient(a));
    out.push_back(claim_rate_remedy(a));
    out.push_back(claim_rate_table1(a));
    out.push_back(claim_fourier_basis());
  }
  return out;
}

std::string claims_json(const std::vector<Claim>& claims) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const Claim& c : claims) {
    j.push_back({{"claim", c.claim},
                 {"scenario", c.scenario},
                 {"criterion", c.criterion},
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
