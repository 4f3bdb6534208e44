#include "smlc/scenario/report.hpp"

#include <cmath>
#include <cstdio>

namespace smlc::scenario {

namespace {
std::string num(const std::optional<double>& v, const char* fmt = "%.4g") {
  if (!v) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, *v);
  return buf;
}
}  // namespace

std::string headline_table(const RunOutput& run) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-14s %-9s %14s %14s %10s %10s %10s %12s\n", "controller",
                "status", "steady_rms_um", "f0_amp_um", "to_10pct", "to_1pct", "u_rms_a",
                "conv_factor");
  out += line;
  const double f0 = run.scenario.disturbance.f0_hz;
  for (const ControllerOutcome& c : run.controllers) {
    std::optional<double> f0_amp;
    if (auto it = c.metrics.harmonics_um.find(f0); it != c.metrics.harmonics_um.end()) {
      f0_amp = it->second;
    }
    const auto periods = [](const std::optional<int>& p) {
      return p ? std::to_string(*p) : std::string("never");
    };
    std::optional<double> factor;
    // No factor when the analysis gave no verdict (NaN: not certified).
    if (c.convergence && std::isfinite(c.convergence->exact.factor_per_period)) {
      factor = c.convergence->exact.factor_per_period;
    }
    if (c.peer_factor && std::isfinite(*c.peer_factor)) factor = c.peer_factor;
    std::string status = to_string(c.status);
    if (c.diverged_at_s) {
      char at[64];
      std::snprintf(at, sizeof at, "@%.4gs", *c.diverged_at_s);
      status += at;
    }
    std::snprintf(line, sizeof line, "%-14s %-9s %14s %14s %10s %10s %10s %12s\n", c.name.c_str(),
                  status.c_str(), num(c.metrics.steady_rms_um).c_str(), num(f0_amp).c_str(),
                  periods(c.metrics.periods_to_10pct).c_str(),
                  periods(c.metrics.periods_to_1pct).c_str(), num(c.metrics.u_rms_a).c_str(),
                  c.learning ? num(factor, "%.6g").c_str() : "");
    out += line;
  }
  return out + repeatable_table(run);
}

std::string repeatable_table(const RunOutput& run) {
  const Scenario& s = run.scenario;
  if (s.runout.empty()) return "";
  const bool track = s.metrics.position_unit == "track";
  const double pitch = s.metrics.track_pitch_um;
  const double to_unit = track ? 1.0 / pitch : 1.0;
  const std::string unit = track ? "track" : "um";
  std::vector<int> orders;
  for (const int n : s.runout.harmonic_orders) {
    if (2 * static_cast<std::int64_t>(n) * run.geometry.window_periods <=
        run.geometry.window_samples) {
      orders.push_back(n);
    }
  }
  std::string out = "\nrepeatable / non-repeatable PES (" + unit + "):\n";
  char cell[64];
  std::snprintf(cell, sizeof cell, "%-14s %12s %12s %12s", "controller", "RPEpp", "NRPE_3sigma",
                "PES_3sigma");
  out += cell;
  for (const int n : orders) {
    std::snprintf(cell, sizeof cell, " %12s", ("RPE@" + std::to_string(n) + "f0").c_str());
    out += cell;
  }
  out += "\n";
  for (const ControllerOutcome& c : run.controllers) {
    std::snprintf(cell, sizeof cell, "%-14s", c.name.c_str());
    out += cell;
    const auto& r = c.metrics.repeatable;
    const auto put = [&](const std::optional<double>& v) {
      std::snprintf(cell, sizeof cell, " %12s", num(v).c_str());
      out += cell;
    };
    const auto value = [&](double v) {
      return r ? std::optional<double>(v * to_unit) : std::nullopt;
    };
    put(value(r ? r->rpe_pp : 0));
    put(value(r ? r->nrpe_3sigma : 0));
    put(value(r ? r->pes_3sigma : 0));
    for (const int n : orders) {
      put(r ? value(analysis::rpe_harmonic_amplitude(*r, n * run.geometry.window_periods))
            : std::nullopt);
    }
    out += "\n";
  }
  return out;
}

}  // namespace smlc::scenario
