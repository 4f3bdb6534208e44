// The peers of the SMLC as scenario controllers (issue 14, docs/controllers.md): rc* (the plug-in
// repetitive controller, kernel/repetitive.hpp) and afc* (adaptive feedforward cancellation,
// kernel/afc.hpp), each a plug-in on an lti controller's C(z) (kernel/peer_plugin.hpp), with
// its gains tuned by its own analysis when they are not given.
#include <algorithm>
#include <cmath>
#include <set>

#include "detail.hpp"
#include "smlc/analysis/afc.hpp"
#include "smlc/analysis/repetitive.hpp"
#include "smlc/scenario/keys.hpp"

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
    if (fc_given && !(r.q_cutoff_hz < fs / 2)) {
      L.add(pre + "q_cutoff_hz", shown(L, pre + "q_cutoff_hz"),
            "must be below sample_rate_hz / 2 = " + format_value(fs / 2) + " Hz");
    }
    const double n = std::round(period * fs);
    const double reach = std::max(r.q_half_order, 0) + std::max(r.lead_samples, 0) + 1.0;
    if (!(n >= reach)) {
      L.add(pre + "period_s", format_value(period),
            "is " + format_value(n) + " samples at " + format_value(fs) +
                " Hz: the memory of one period needs N = round(T fs) >= q_half_order + "
                "lead_samples + 1 = " +
                format_value(reach));
    } else if (n > static_cast<double>(RepetitiveConfig{}.max_samples)) {
      L.add(pre + "period_s", format_value(period),
            "is " + format_value(n) + " samples: at most " +
                std::to_string(RepetitiveConfig{}.max_samples) + " samples of memory");
    } else if (std::abs(period * fs - n) > 1e-9 * n) {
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
  if (orders.empty() && !L.given(hkey)) {
    L.add(hkey, "[]",
          "the disturbance has no harmonic to cancel: give harmonics (orders n of n/T)");
  } else if (orders.empty() && hv) {
    L.add(hkey, htext, "must list at least one harmonic order");
  }
  if (orders.size() > static_cast<std::size_t>(kMaxAfcHarmonics)) {
    L.add(hkey, htext,
          "has " + std::to_string(orders.size()) + " harmonics: at most " +
              std::to_string(kMaxAfcHarmonics));
    orders.resize(kMaxAfcHarmonics);
  }
  for (std::size_t i = 0; i < orders.size(); ++i) {
    if (std::count(orders.begin(), orders.begin() + static_cast<std::ptrdiff_t>(i), orders[i])) {
      L.add(hkey, htext, "order " + std::to_string(orders[i]) + " is listed twice");
    }
    if (!(orders[i] / period < fs / 2)) {
      L.add(hkey, htext,
            "harmonic " + std::to_string(orders[i]) + " / T = " + format_value(orders[i] / period) +
                " Hz must be below the Nyquist frequency sample_rate_hz / 2 = " +
                format_value(fs / 2) + " Hz");
    }
  }
  a.count = static_cast<int>(orders.size());
  for (std::size_t i = 0; i < orders.size(); ++i) {
    a.harmonics[i].order = orders[i];
    a.harmonics[i].mu = std::nan("");
    a.harmonics[i].phase_rad = std::nan("");
  }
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
    for (std::size_t i = 0; i < orders.size(); ++i) {
      (std::string(leaf) == "mu" ? a.harmonics[i].mu : a.harmonics[i].phase_rad) = vals[i];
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

}  // namespace detail
}  // namespace smlc::scenario
