// The peers of the SMLC as scenario controllers (issue 14, docs/controllers.md): rc* (the plug-in
// repetitive controller, kernel/repetitive.hpp) and afc* (adaptive feedforward cancellation,
// kernel/afc.hpp), each a plug-in on an lti controller's C(z) (kernel/peer_plugin.hpp), with
// its gains tuned by its own analysis when they are not given.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "detail.hpp"
#include "smlc/analysis/afc.hpp"
#include "smlc/analysis/convergence.hpp"
#include "smlc/analysis/repetitive.hpp"
#include "smlc/control/validate_peers.hpp"
#include "smlc/scenario/keys.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::scenario {

namespace {

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

std::string shown(detail::LoaderAccess& L, const std::string& key) {
  const nlohmann::json* v = L.usable(key);
  return v ? detail::value_text(*v) : "";
}

// Sentinels of a gain to be tuned (resolve_peers replaces them).
constexpr int kTuned = -1;

}  // namespace

StateSpace peer_map(const Scenario& s, const ControllerConfig& c) {
  const InjectionPoint inject =
      c.inject == "before_filters" ? InjectionPoint::kBeforeFilters : InjectionPoint::kPlantInput;
  // The surface's two states (previous error, integral) come last and only observe the loop:
  // dropped (the integral's eigenvalue 1 would make the response at 0 Hz singular).
  ControllerConfig probe = c;
  probe.smlc.Lambda = 0;
  probe.smlc.Gamma = 0;
  const StateSpace lifted = lifted_feedback_loop(s, probe, inject, LearningSignal::kSurface);
  const int n = lifted.nstates() - 2;
  // w enters with the feedback's sign (u = ... - w): the map is minus the lifted w~ -> e.
  StateSpace g(lifted.A().topLeftCorner(n, n), lifted.B().block(0, 0, n, 1),
               -lifted.C().block(0, 0, 1, n), -lifted.D().block(0, 0, 1, 1), lifted.dt());
  // The peer learns from the measured error: the sensor's delay of D whole samples.
  if (s.sensor.delay_samples > 0) g = series(g, discrete_delay(s.sensor.delay_samples, g.dt()));
  return g;
}

std::vector<int> peer_default_harmonics(const Scenario& s) {
  std::set<int> orders;
  if (s.disturbance.bias_a != 0) orders.insert(0);
  for (std::size_t i = 0; i < s.disturbance.harmonic_orders.size(); ++i) {
    const double a = i < s.disturbance.harmonic_amplitudes_a.size()
                         ? s.disturbance.harmonic_amplitudes_a[i]
                         : 1.0;
    if (a != 0) orders.insert(s.disturbance.harmonic_orders[i]);
  }
  for (std::size_t i = 0; i < s.runout.harmonic_orders.size(); ++i) {
    const double a =
        i < s.runout.harmonic_amplitudes_um.size() ? s.runout.harmonic_amplitudes_um[i] : 1.0;
    if (a != 0) orders.insert(s.runout.harmonic_orders[i]);
  }
  return {orders.begin(), orders.end()};
}

std::vector<double> peer_learned_hz(const Scenario& s, const ControllerConfig& c) {
  const double fs = s.sample_rate_hz;
  const std::int64_t n = repetitive_period_samples(c.rc.period_s, 1.0 / fs);
  std::vector<double> learn;
  for (int h : peer_default_harmonics(s)) {
    const double f = h * fs / static_cast<double>(n);
    if (f < fs / 2) learn.push_back(f);
  }
  if (learn.empty()) learn.push_back(fs / static_cast<double>(n));
  return learn;
}

PeerPrediction predict_peer(const Scenario& s, const ControllerConfig& c) {
  if (!c.is_peer()) throw std::invalid_argument("controllers." + c.name + " is not a peer");
  const double fs = s.sample_rate_hz;
  const StateSpace g = peer_map(s, c);
  PeerPrediction p;
  if (c.peer == "rc") {
    const StateSpace t_map(g.A(), g.B(), -g.C(), -g.D(), g.dt());  // w -> e is -T
    const std::vector<double> learn = peer_learned_hz(s, c);
    const double harmonic =
        fs / static_cast<double>(repetitive_period_samples(c.rc.period_s, 1.0 / fs));
    int top = 0;
    for (double f : learn) top = std::max(top, static_cast<int>(std::lround(f / harmonic)));
    const analysis::RepetitiveCheck chk = analysis::check_repetitive(c.rc, fs, t_map, top);
    for (double f : learn) {
      const auto h = static_cast<std::size_t>(std::lround(f / harmonic));
      p.harmonic_hz.push_back(chk.harmonic_hz[h]);
      p.harmonic_factor.push_back(chk.harmonic_factor[h]);
    }
    p.stable = chk.stable;
    p.basis =
        "predicted per period: max |Q (1 - k_r z^k T)| at the learned harmonics "
        "(check_repetitive)";
  } else {
    const analysis::AfcPrediction a = analysis::predict_afc(c.afc, fs, g);
    p.harmonic_hz = a.harmonic_hz;
    p.harmonic_factor = a.factor_per_period;
    p.stable = a.stable;
    p.basis =
        "predicted per period: max |p_h|^(fs T) over the harmonics, p_h the closed-loop "
        "pole nearest e^{j omega_h} (predict_afc)";
  }
  for (double f : p.harmonic_factor) p.factor_per_period = std::max(p.factor_per_period, f);
  return p;
}

namespace detail {

bool is_peer_name(std::string_view name) {
  return starts_with(name, "rc") || starts_with(name, "afc");
}

void read_peer_controller(LoaderAccess& L, ControllerConfig& c, const Scenario& s) {
  c.learning = true;
  c.peer = starts_with(c.name, "rc") ? "rc" : "afc";
  const std::string pre = "controllers." + c.name + ".";
  // The numeric ranges of the key table (the loader's generic check leaves controllers.* to
  // their own loaders): a value out of range is reported and then treated as not given.
  std::set<std::string> out_of_range;
  for (const char* leaf : {"period_s", "target_factor", "kr", "lead_samples", "q_half_order",
                           "q_cutoff_hz", "harmonics", "mu"}) {
    const std::string key = pre + leaf;
    const nlohmann::json* v = L.usable(key);
    const KeySpec* spec = find_key(key);
    if (!v || !spec) continue;
    const auto ok = [&](const nlohmann::json& x) {
      if (!x.is_number()) return true;
      const double d = x.get<double>();
      return std::isfinite(d) && (spec->lo_open ? d > spec->lo : d >= spec->lo) && d <= spec->hi;
    };
    bool all = true;
    if (v->is_array()) {
      for (const auto& x : *v) all = all && ok(x);
    } else {
      all = ok(*v);
    }
    if (!all) {
      L.add(key, detail::value_text(*v), range_rule(*spec));
      out_of_range.insert(leaf);
    }
  }
  const auto usable = [&](const std::string& leaf) -> const nlohmann::json* {
    return out_of_range.count(leaf) ? nullptr : L.usable(pre + leaf);
  };
  const auto num = [&](const std::string& leaf, double def) {
    const nlohmann::json* v = usable(leaf);
    return v ? v->get<double>() : def;
  };
  const auto integer = [&](const std::string& leaf, std::int64_t def) {
    const nlohmann::json* v = usable(leaf);
    return v ? v->get<std::int64_t>() : def;
  };
  if (const nlohmann::json* fb = L.usable(pre + "feedback");
      fb && !fb->get<std::string>().empty()) {
    c.feedback = fb->get<std::string>();
  } else if (!L.given(pre + "feedback")) {
    L.add(pre + "feedback", "(missing)",
          "required: the name of an lti controller of this file, the baseline C(z) the " + c.peer +
              " plugs into (docs/controllers.md)");
    c.feedback = "";
  } else {
    L.add(pre + "feedback", shown(L, pre + "feedback"),
          "must name an lti controller of this file (not empty)");
  }
  if (const nlohmann::json* v = L.usable(pre + "inject")) c.inject = v->get<std::string>();
  c.learn_from = "feedback";  // not used by the peers (each learns from e itself)
  c.target_factor = num("target_factor", 0.5);
  const double period = num("period_s", s.period_s());
  const double fs = s.sample_rate_hz;
  if (c.peer == "rc") {
    RepetitiveConfig& r = c.rc;
    r.period_s = period;
    r.kr = usable("kr") ? num("kr", 0) : std::nan("");
    r.lead_samples = static_cast<int>(std::clamp<std::int64_t>(
        integer("lead_samples", kTuned), kTuned, std::numeric_limits<int>::max()));
    const bool m_given = usable("q_half_order") != nullptr;
    const bool fc_given = usable("q_cutoff_hz") != nullptr;
    r.q_half_order = m_given ? static_cast<int>(integer("q_half_order", 0)) : kTuned;
    r.q_cutoff_hz = num("q_cutoff_hz", 0);
    if (fc_given && !m_given && L.given(pre + "q_cutoff_hz")) {
      L.add(pre + "q_cutoff_hz", shown(L, pre + "q_cutoff_hz"),
            "give q_half_order with it (the Q-filter's 2m + 1 taps), or neither (both tuned)");
    }
    if (m_given && r.q_half_order > 0 && !fc_given && !L.given(pre + "q_cutoff_hz")) {
      L.add(pre + "q_half_order", shown(L, pre + "q_half_order"),
            "needs q_cutoff_hz, the Q-filter's cut-off (Hz, below sample_rate_hz / 2)");
    }
    if (m_given && r.q_half_order == 0 && fc_given) {
      L.add(pre + "q_cutoff_hz", shown(L, pre + "q_cutoff_hz"),
            "not used with q_half_order = 0 (Q = 1); leave it out");
    }
    // The block's own rules (control/validate_peers.hpp's find_problems, as the Python
    // bindings use them) on what is given; a gain left to tune at its least reach (k = m = 0,
    // k_r = 0). A missing cut-off with m > 0 is reported above.
    RepetitiveConfig probe = r;
    if (std::isnan(probe.kr)) probe.kr = 0;
    if (probe.lead_samples == kTuned) probe.lead_samples = 0;
    if (probe.q_half_order == kTuned) probe.q_half_order = 0;
    bool period_reported = false;
    for (const Problem& p : find_problems(probe, 1.0 / fs)) {
      if (p.key == "sample_time_s") continue;  // sample_rate_hz: the loader's own rule
      if (p.key == "q_cutoff_hz" && !fc_given) continue;
      const std::string v = shown(L, pre + p.key);
      L.add(pre + p.key, v.empty() ? p.value : v, p.message, p.severity);
      period_reported = period_reported || p.key == "period_s";
    }
    const double n = std::round(period * fs);
    if (!period_reported && std::abs(period * fs - n) > 1e-9 * n) {
      L.add(pre + "period_s", format_value(period),
            "is " + format_value(period * fs) + " samples at " + format_value(fs) +
                " Hz: the memory holds N = " + format_value(n) +
                " (rounded), a period mismatch of " + format_value(period - n / fs) +
                " s the repetitive controller does not follow",
            Problem::Severity::kWarning);
    }
    return;
  }
  AfcConfig& a = c.afc;
  a.period_s = period;
  const nlohmann::json* hv = usable("harmonics");
  std::vector<int> orders;
  if (hv) {
    for (const auto& x : *hv) orders.push_back(static_cast<int>(x.get<std::int64_t>()));
  } else if (!L.given(pre + "harmonics")) {
    orders = peer_default_harmonics(s);
  }
  const std::string hkey = pre + "harmonics";
  const std::string htext =
      hv ? detail::value_text(*hv) : detail::value_text(nlohmann::json(orders));
  const bool none_by_default = orders.empty() && !L.given(hkey);
  if (none_by_default) {
    L.add(hkey, "[]",
          "the disturbance has no harmonic to cancel: give harmonics (orders n of n/T)");
  }
  // mu and phase_rad: one per harmonic; a value not given (NaN) is tuned by resolve_peers.
  std::vector<double> mu(orders.size(), std::nan("")), phase(orders.size(), std::nan(""));
  bool mu_given = false, phase_given = false;
  for (const char* leaf : {"mu", "phase_rad"}) {
    const nlohmann::json* v = usable(leaf);
    if (!v) continue;
    const auto vals = v->get<std::vector<double>>();
    if (vals.size() != orders.size()) {
      L.add(pre + leaf, detail::value_text(*v),
            "must have one value per harmonic (" + std::to_string(orders.size()) + ": " + htext +
                ")");
      continue;
    }
    (std::string(leaf) == "mu" ? mu : phase) = vals;
    (std::string(leaf) == "mu" ? mu_given : phase_given) = true;
  }
  // The block's own rules (control/validate_peers.hpp's find_problems: at most
  // kMaxAfcHarmonics, orders distinct and below Nyquist, mu and phase finite), each reported at
  // the scenario key that holds it (harmonics[i].order -> harmonics, .mu -> mu, .phase_rad ->
  // phase_rad) with that key's value; a gain left to tune checked as 0 (a given one as written:
  // a nan is reported, not tuned).
  a.count = static_cast<int>(std::min<std::size_t>(orders.size(), kMaxAfcHarmonics));
  AfcConfig probe;
  probe.period_s = period;
  probe.count =
      static_cast<int>(std::min<std::size_t>(orders.size(), std::numeric_limits<int>::max()));
  for (int i = 0; i < a.count; ++i) {
    const auto u = static_cast<std::size_t>(i);
    a.harmonics[u] = {orders[u], mu[u], phase[u]};
    probe.harmonics[u] = {orders[u], mu_given ? mu[u] : 0.0, phase_given ? phase[u] : 0.0};
  }
  const auto text_of = [&](const char* leaf) {
    const nlohmann::json* v = usable(leaf);
    return v ? detail::value_text(*v) : std::string();
  };
  for (const Problem& p : find_problems(probe, 1.0 / fs)) {
    if (p.key == "sample_time_s") continue;  // sample_rate_hz: the loader's own rule
    // No usable list: reported above (none by default) or by the key's own check.
    if (p.key == "harmonics" && orders.empty() && !hv) continue;
    const std::size_t dot = p.key.rfind('.');
    const std::string field = dot == std::string::npos ? p.key : p.key.substr(dot + 1);
    if (p.key == "harmonics" || field == "order") {
      L.add(hkey, htext, p.message, p.severity);
    } else if (field == "mu" || field == "phase_rad") {
      L.add(pre + field, text_of(field.c_str()), p.message, p.severity);
    } else {
      L.add(pre + p.key, p.value, p.message, p.severity);
    }
  }
}

void resolve_peers(LoaderAccess& L, Scenario& s, bool check_stability) {
  const double fs = s.sample_rate_hz;
  for (ControllerConfig& c : s.controllers) {
    if (!c.is_peer()) continue;
    const std::string key = "controllers." + c.name;
    StateSpace g;
    try {
      g = peer_map(s, c);
    } catch (const std::exception& e) {
      L.add(key, "", std::string("its loop cannot be built: ") + e.what());
      continue;
    }
    if (c.peer == "rc") {
      RepetitiveConfig& r = c.rc;
      const bool tune_q = r.q_half_order == kTuned;
      const bool tune_lead = r.lead_samples == kTuned;
      const bool tune_kr = std::isnan(r.kr);
      const std::vector<double> learn = peer_learned_hz(s, c);
      const StateSpace t_map(g.A(), g.B(), -g.C(), -g.D(), g.dt());  // w -> e is -T
      if (tune_q || tune_lead || tune_kr) {
        RepetitiveConfig base = r;
        if (tune_q) base.q_half_order = 0;
        if (tune_lead) base.lead_samples = 0;
        if (tune_kr) base.kr = 0;
        try {
          const analysis::RepetitiveTuning t = analysis::tune_repetitive(
              base, tune_q, tune_lead, tune_kr, fs, t_map, learn, c.target_factor);
          if (!t.found) {
            L.add(key, "", "the repetitive controller cannot be tuned on this loop: " + t.message);
            continue;
          }
          r = t.config;
        } catch (const std::exception& e) {
          L.add(key, "", std::string("the repetitive controller cannot be tuned: ") + e.what());
          continue;
        }
      }
      if (!check_stability) continue;
      try {
        const analysis::RepetitiveCheck chk = analysis::check_repetitive(r, fs, t_map, 0);
        if (!chk.stable) L.add(key, "", chk.message);
      } catch (const std::exception& e) {
        L.add(key, "", e.what());
      }
      continue;
    }
    AfcConfig& a = c.afc;
    bool tune = false;
    for (int i = 0; i < a.count; ++i) {
      const AfcHarmonic& h = a.harmonics[static_cast<std::size_t>(i)];
      tune = tune || std::isnan(h.mu) || std::isnan(h.phase_rad);
    }
    try {
      if (tune) {
        std::vector<int> orders;
        for (int i = 0; i < a.count; ++i)
          orders.push_back(a.harmonics[static_cast<std::size_t>(i)].order);
        const AfcConfig t = analysis::tune_afc(orders, a.period_s, fs, g, c.target_factor);
        for (int i = 0; i < a.count; ++i) {
          AfcHarmonic& h = a.harmonics[static_cast<std::size_t>(i)];
          if (std::isnan(h.mu)) h.mu = t.harmonics[static_cast<std::size_t>(i)].mu;
          if (std::isnan(h.phase_rad))
            h.phase_rad = t.harmonics[static_cast<std::size_t>(i)].phase_rad;
        }
      }
      if (!check_stability) continue;
      const analysis::AfcPrediction p = analysis::predict_afc(a, fs, g);
      if (!p.stable) {
        L.add(key, "spectral radius " + format_value(p.spectral_radius),
              "the AFC on this loop is unstable (a closed-loop pole of its LTI equivalent is "
              "outside the unit circle): lower mu or correct phase_rad");
      }
    } catch (const std::exception& e) {
      L.add(key, "", std::string("the AFC cannot be tuned or analysed on this loop: ") + e.what());
    }
  }
}

// The rule (docs/controllers.md section 4): the predicted factor per period of the Q = 0
// linearisation (analyze_convergence, the number in summary.json), on the grid KL 2^(k/2)
// anchored at the KL given. If KL meets the target, K_L is lowered while it still does (the
// smallest grid K_L that meets it). If KL is slower, K_L is walked up while the factor falls,
// else down while it falls (down first while the loop diverges), stopping at the first K_L
// that meets the target, else keeping the fastest found. At most kSteps analyses a walk.
void resolve_smlc_gain(LoaderAccess& L, Scenario& s) {
  constexpr int kSteps = 12;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (ControllerConfig& c : s.controllers) {
    if (!c.learning || c.is_peer() || !c.tune_kl) continue;
    const std::string key = "controllers." + c.name + ".target_factor";
    const double target = c.target_factor;
    std::string last_error;
    // The factor per period at K_L, +inf when it diverges or is not determined.
    const auto factor = [&](double kl) {
      ControllerConfig t = c;
      t.smlc.KL = kl;
      try {
        const analysis::ConvergenceReport r =
            analysis::analyze_convergence(convergence_inputs(s, t));
        if (r.verdict == analysis::Verdict::kConverges) return r.exact.factor_per_period;
        last_error = "K_L = " + format_value(kl) + ": " + analysis::to_string(r.verdict);
      } catch (const std::exception& e) {
        last_error = "K_L = " + format_value(kl) + ": " + e.what();
      }
      return kInf;
    };
    const double kl0 = c.smlc.KL;
    const double ratio = std::sqrt(2.0);
    double best_kl = kl0;
    double best = factor(kl0);
    if (best <= target) {
      for (int i = 0; i < kSteps; ++i) {
        const double f = factor(best_kl / ratio);
        if (!(f <= target)) break;
        best_kl /= ratio;
        best = f;
      }
    }
    // Up, then down if up did not help; only down from a diverging KL.
    const bool converges_at_start = std::isfinite(best);
    for (const double step : {ratio, 1.0 / ratio}) {
      if (best <= target || (!converges_at_start && step > 1.0)) continue;
      double kl = kl0;
      bool moved = false;
      for (int i = 0; i < kSteps && best > target; ++i) {
        kl *= step;
        const double f = factor(kl);
        if (std::isfinite(best) && !(f < best)) break;
        if (f < best) {
          best = f;
          best_kl = kl;
          moved = true;
        }
      }
      if (moved) break;
    }
    if (!std::isfinite(best)) {
      L.add(key, format_value(target),
            "no K_L tried (KL = " + format_value(kl0) + " down to 2^-" +
                std::to_string(kSteps / 2) + " of it) converges by the SMLC's analysis (last: " +
                last_error + "): give KL without target_factor, or change the loop");
      continue;
    }
    c.smlc.KL = best_kl;
    if (best > target) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "not reached: the fastest K_L found, %.6g A/um, gives %.6g per period by the "
                    "SMLC's analysis (tuned from KL = %.6g)",
                    best_kl, best, kl0);
      L.add(key, format_value(target), buf, Problem::Severity::kWarning);
    }
  }
}

}  // namespace detail
}  // namespace smlc::scenario
