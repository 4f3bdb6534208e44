// Scenario tables [[events]]: sensor dropouts, glitches, actuator limits, disturbance changes
// and controller period changes, each on an integer tick of the run. Called by load.cpp's
// build(); the keys (events[].KEY) are in the key table (keys.cpp).
#include <algorithm>
#include <cmath>
#include <limits>

#include "loader.hpp"
#include "smlc/scenario/limits.hpp"
#include "smlc/sim/simulation.hpp"

namespace smlc::scenario {

std::string_view event_value_key(std::string_view kind) noexcept {
  if (kind == "sensor_dropout") return "samples";
  if (kind == "measurement_glitch") return "size_um";
  if (kind == "actuator_limit") return "limit_a";
  if (kind == "disturbance_scale") return "factor";
  if (kind == "disturbance_phase_jump") return "phase_rad";
  if (kind == "disturbance_frequency") return "f0_hz";
  if (kind == "controller_period") return "period_s";
  return "";
}

namespace detail {

using Sev = Problem::Severity;

// [[events]]: each with a kind, a time (s or periods, not both) and its kind's parameter.
void build_events(Loader& L, Scenario& s) {
  const json* ev = L.find("events");
  if (!ev || L.is_bad("events")) return;
  const double fs = s.sample_rate_hz;
  const std::int64_t ticks = s.ticks();
  static const std::vector<std::string> kValueKeys = {"samples",   "size_um", "limit_a", "factor",
                                                      "phase_rad", "f0_hz",   "period_s"};
  for (std::size_t i = 0; i < ev->size(); ++i) {
    const json& t = (*ev)[i];
    const std::string pre = "events[" + std::to_string(i + 1) + "]";
    const auto ok = [&](const std::string& leaf) {
      return t.contains(leaf) && !L.is_bad(pre + "." + leaf);
    };
    EventConfig e;
    if (!t.contains("kind")) {
      L.add(pre + ".kind", "(missing)",
            "required: sensor_dropout, measurement_glitch, actuator_limit, disturbance_scale, "
            "disturbance_phase_jump, disturbance_frequency or controller_period");
      continue;
    }
    if (!ok("kind")) continue;
    e.kind = t["kind"].get<std::string>();
    const std::string vkey(event_value_key(e.kind));
    // The kind's parameter is required; the other kinds' parameters are errors.
    for (const std::string& k : kValueKeys) {
      if (k != vkey && t.contains(k)) {
        std::string owner;
        for (const char* kind :
             {"sensor_dropout", "measurement_glitch", "actuator_limit", "disturbance_scale",
              "disturbance_phase_jump", "disturbance_frequency", "controller_period"}) {
          if (event_value_key(kind) == k) owner = kind;
        }
        L.add(pre + "." + k, L.shown(pre + "." + k, t[k]),
              "applies to kind = \"" + owner + "\" only (this event's kind is \"" + e.kind +
                  "\"; it takes " + vkey + ")");
      }
    }
    if (t.contains("controller") && e.kind != "controller_period") {
      L.add(
          pre + ".controller", value_text(t["controller"]),
          "applies to kind = \"controller_period\" only (this event's kind is \"" + e.kind + "\")");
    }
    bool value_ok = true;
    if (!t.contains(vkey)) {
      const KeySpec* spec = find_key("events[]." + vkey);
      L.add(pre + "." + vkey, "(missing)",
            "required with kind = \"" + e.kind + "\": " + std::string(spec ? spec->doc : "") +
                (spec && spec->unit != "-" ? " (" + std::string(spec->unit) + ")" : ""));
      value_ok = false;
    } else if (!ok(vkey)) {
      value_ok = false;
    } else if (vkey == "samples") {
      e.samples = t[vkey].get<std::int64_t>();
    } else {
      e.value = t[vkey].get<double>();
    }
    // When: seconds or periods of 1/f0, inside the run.
    const bool has_s = t.contains("time_s"), has_p = t.contains("time_periods");
    if (has_s && has_p) {
      L.add(pre + ".time_periods", L.shown(pre + ".time_periods", t["time_periods"]),
            "give either time_s (s) or time_periods (periods of 1/f0), not both");
    } else if (!has_s && !has_p) {
      L.add(pre + ".time_s", "(missing)",
            "required: when the event happens, time_s (s) or time_periods (periods of 1/f0)");
    } else if (has_s && ok("time_s")) {
      e.time_s = t["time_s"].get<double>();
      const double x = *e.time_s * fs;
      // A time on a tick to 1e-9 of a sample is that tick (0.3 s at 100 kHz: tick 30000); a
      // tick beyond any int64 is not converted (the cast would be undefined).
      const double tick = std::abs(x - std::round(x)) < 1e-9 ? std::round(x) : std::ceil(x);
      e.tick =
          tick < 9e18 ? static_cast<std::int64_t>(tick) : std::numeric_limits<std::int64_t>::max();
      if (!(e.tick < ticks)) {
        L.add(pre + ".time_s", format_value(*e.time_s),
              "must be < the duration " + format_value(s.duration_s) +
                  " s (the event falls on tick " + std::to_string(e.tick) + " of " +
                  std::to_string(ticks) + ")");
      }
    } else if (has_p && ok("time_periods")) {
      e.time_periods = t["time_periods"].get<double>();
      const double p = *e.time_periods;
      // Whole periods start where the metrics' periods do: tick ceil(j fs T), exactly.
      const double tick = std::ceil(p * fs * s.period_s() - 1e-9);
      e.tick = !(tick < 9e18) ? std::numeric_limits<std::int64_t>::max()
               : p == std::floor(p) && p < 1e12
                   ? sim::period_start_tick(fs, s.period_s(), static_cast<std::int64_t>(p))
                   : static_cast<std::int64_t>(tick);
      if (!(e.tick < ticks)) {
        L.add(pre + ".time_periods", format_value(p),
              "must be < the duration " + format_value(s.duration_s * s.disturbance.f0_hz) +
                  " periods (the event falls on tick " + std::to_string(e.tick) + " of " +
                  std::to_string(ticks) + ")");
      }
    }
    // Cross-key rules of the kinds.
    if (e.kind == "sensor_dropout" && value_ok && e.tick < ticks && e.samples > ticks - e.tick) {
      // Never silently nothing: a dropout past the end of the run lasts to its end.
      L.add(pre + ".samples", L.shown(pre + ".samples", t["samples"]),
            "runs past the end of the run (" + std::to_string(ticks - e.tick) +
                " samples are left after the event's tick " + std::to_string(e.tick) +
                "): the measurement is missing to the end of the run",
            Sev::kWarning);
      e.samples = ticks - e.tick;
    }
    if (e.kind == "controller_period") {
      if (std::none_of(s.controllers.begin(), s.controllers.end(),
                       [](const ControllerConfig& c) { return c.learning; })) {
        L.add(pre + ".kind", "\"controller_period\"",
              "needs a learning controller (smlc*): the scenario has none to tell the period");
      }
      if (ok("controller")) {
        e.controller = t["controller"].get<std::string>();
        const auto it =
            std::find_if(s.controllers.begin(), s.controllers.end(),
                         [&](const ControllerConfig& c) { return c.name == e.controller; });
        if (it == s.controllers.end() || !it->learning) {
          std::string names;
          for (const auto& c : s.controllers) {
            if (c.learning) names += (names.empty() ? "" : ", ") + c.name;
          }
          L.add(pre + ".controller", "\"" + e.controller + "\"",
                "must name a learning controller of the scenario (" +
                    (names.empty() ? std::string("it has none") : names) + ")");
        }
      }
      if (value_ok) {
        for (const auto& c : s.controllers) {
          if (!c.learning || c.is_peer() || (!e.controller.empty() && c.name != e.controller)) {
            continue;  // a peer's period is fixed at init (the event leaves it alone)
          }
          if (c.smlc.N >= 2 && !s.allow_undersampled_basis &&
              !basis_fits(c.smlc, e.value, 1 / fs)) {
            L.add(pre + ".period_s", format_value(e.value),
                  c.smlc.basis == BasisKind::kFourier
                      ? "controllers." + c.name + " needs T > 2 H dt = " +
                            format_value(2 * fourier_harmonics(c.smlc) / fs) +
                            " s (its highest harmonic H/T below the Nyquist frequency)"
                      : "controllers." + c.name + " needs T/N >= dt = " + format_value(1 / fs) +
                            " s with N = " + std::to_string(c.smlc.N) +
                            " (Eq. 14: the support d = 2T/N spans at least two samples)");
          }
        }
      }
    }
    if (e.kind == "disturbance_frequency" && value_ok) {
      for (int h : s.disturbance.harmonic_orders) {
        if (!(h * e.value < fs / 2)) {
          L.add(pre + ".f0_hz", format_value(e.value),
                "harmonic " + std::to_string(h) + " x f0_hz = " + format_value(h * e.value) +
                    " Hz must be below the Nyquist frequency sample_rate_hz / 2 = " +
                    format_value(fs / 2) + " Hz");
          break;
        }
      }
    }
    s.events.push_back(e);
  }
}

}  // namespace detail
}  // namespace smlc::scenario
