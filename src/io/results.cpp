#include "smlc/io/results.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "smlc/io/files.hpp"
#include "smlc/version.hpp"

namespace smlc::io {

using ojson = nlohmann::ordered_json;

std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

namespace {

ojson opt(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? ojson(*v) : ojson(nullptr);
}
ojson opt_int(const std::optional<int>& v) { return v ? ojson(*v) : ojson(nullptr); }
ojson finite_or_null(double v) { return std::isfinite(v) ? ojson(v) : ojson(nullptr); }

ojson list(const std::vector<double>& v) {
  ojson a = ojson::array();
  for (double x : v) a.push_back(finite_or_null(x));
  return a;
}

// The repeatable / non-repeatable split (DESIGN.md section 6): the discard and the revolutions
// used, then rpe_pp, nrpe_3sigma, pes_3sigma in the scenario's position unit (_um, or _track)
// and, with a track pitch, in % of it (_pct_tp). null when not computed (too short a run, a
// repeat window that is not exact, a diverged controller).
ojson repeatable_json(const analysis::ControllerMetrics& m, const analysis::RunDescription& s,
                      const analysis::RecordGeometry& g) {
  if (!m.repeatable) return nullptr;
  const analysis::RepeatableMetrics& r = *m.repeatable;
  ojson o;
  o["signal"] = "pes";
  o["discard_s"] = static_cast<double>(r.discard_samples) / s.sample_rate_hz;
  o["samples_per_revolution"] = r.sectors;
  o["revolutions"] = r.revolutions;
  const double pitch = s.track_pitch_um;
  const bool track = s.position_unit == "track";
  const std::string unit = track ? "_track" : "_um";
  const std::pair<const char*, double> values[] = {
      {"rpe_pp", r.rpe_pp}, {"nrpe_3sigma", r.nrpe_3sigma}, {"pes_3sigma", r.pes_3sigma}};
  for (const auto& [name, v] : values) {
    o[std::string(name) + unit] = finite_or_null(track ? v / pitch : v);
  }
  if (pitch > 0) {
    for (const auto& [name, v] : values) {
      o[std::string(name) + "_pct_tp"] = finite_or_null(100.0 * v / pitch);
    }
  }
  // With runout harmonics at the sensor: the RPE's amplitude at each (frequency key -> peak
  // amplitude), what the learning removes from the PES.
  if (!s.runout_harmonic_orders.empty()) {
    ojson h = ojson::object();
    for (const int n : s.runout_harmonic_orders) {
      const std::int64_t cycles = static_cast<std::int64_t>(n) * g.window_periods;
      if (2 * cycles > r.sectors) continue;
      const double a = analysis::rpe_harmonic_amplitude(r, cycles);
      h[analysis::frequency_key(n * s.f0_hz)] = finite_or_null(track ? a / pitch : a);
    }
    o["rpe_harmonics" + unit] = h;
  }
  return o;
}

}  // namespace

std::string summary_json(const analysis::RunResults& run) {
  const analysis::RunDescription& s = run.info;
  ojson o;
  o["schema_version"] = kSchemaVersion;
  o["scenario"] = s.name;
  o["smlc_version"] = version();
  o["seed"] = s.seed;
  o["config"] = s.config;
  o["ticks"] = run.sim.ticks;
  o["metrics_period_s"] = s.period_s;
  o["repeat_window_samples"] = run.geometry.window_samples;
  o["repeat_window_periods"] = run.geometry.window_periods;
  o["repeat_window_exact"] = run.geometry.repeat_window_exact;
  o["divergence_bound_um"] = finite_or_null(run.sim.divergence_bound_um);
  ojson& cs = o["controllers"];
  cs = ojson::object();
  const ojson& cfg = s.config.at("controllers");
  for (std::size_t i = 0; i < run.controllers.size(); ++i) {
    const analysis::ControllerOutcome& c = run.controllers[i];
    ojson& j = cs[c.name];
    j["kind"] = c.learning ? "learning" : "baseline";
    j["gains"] = cfg[c.name];
    j["status"] = to_string(c.status);
    j["diverged_at_s"] = opt(c.diverged_at_s);
    j["diverged_cause"] = c.diverged_cause.empty() ? ojson(nullptr) : ojson(c.diverged_cause);
    const analysis::ControllerMetrics& m = c.metrics;
    ojson& mj = j["metrics"];
    mj["period_rms_um"] = list(m.period_rms_um);
    mj["period_peak_to_peak_um"] = list(m.period_peak_to_peak_um);
    mj["steady_rms_um"] = opt(m.steady_rms_um);
    mj["peak_to_peak_um"] = opt(m.peak_to_peak_um);
    mj["three_sigma_um"] = opt(m.three_sigma_um);
    ojson h = ojson::object();
    for (const auto& [f, a] : m.harmonics_um) h[analysis::frequency_key(f)] = finite_or_null(a);
    mj["harmonics_um"] = h;
    mj["periods_to_10pct"] = opt_int(m.periods_to_10pct);
    mj["periods_to_1pct"] = opt_int(m.periods_to_1pct);
    mj["u_rms_a"] = opt(m.u_rms_a);
    mj["u_peak_a"] = opt(m.u_peak_a);
    mj["rpe_peak_to_peak_um"] = opt(m.rpe_peak_to_peak_um);
    mj["nrpe_3sigma_um"] = opt(m.nrpe_3sigma_um);
    mj["repeatable"] = repeatable_json(m, s, run.geometry);
    mj["steady_window_s"] =
        m.steady_end > m.steady_begin
            ? ojson::array({static_cast<double>(m.steady_begin) / s.sample_rate_hz,
                            static_cast<double>(m.steady_end) / s.sample_rate_hz})
            : ojson(nullptr);
    if (c.learning) {
      if (c.convergence) {
        mj["convergence_factor"] = finite_or_null(c.convergence->exact.factor_per_period);
        mj["convergence_factor_basis"] = "predicted per period, Q = 0 unquantised linearisation";
        mj["phase_limit_hz"] = finite_or_null(c.convergence->frequency.phase_limit_hz);
        mj["convergence_verdict"] = analysis::to_string(c.convergence->verdict);
      } else if (c.peer_factor) {
        mj["convergence_factor"] = finite_or_null(*c.peer_factor);
        mj["convergence_factor_basis"] = c.peer_factor_basis;
        mj["phase_limit_hz"] = nullptr;
      } else {
        mj["convergence_factor"] = nullptr;
        mj["phase_limit_hz"] = nullptr;
      }
    }
    const sim::ControllerResult& r = run.sim.controllers[i];
    j["ticks_completed"] = r.ticks_completed;
    j["nonfinite_measurements"] = r.nonfinite_measurements;
    j["saturated_ticks"] = r.saturated_ticks;
  }
  o["warnings"] = run.warnings;
  return o.dump(2) + "\n";
}

std::vector<TimeseriesColumn> timeseries_columns(const analysis::RunResults& run) {
  std::vector<TimeseriesColumn> cols;
  for (std::size_t i = 0; i < run.controllers.size(); ++i) {
    const auto& c = run.controllers[i];
    const sim::Trace& t = run.sim.controllers[i].trace;
    for (const auto& sig : run.info.record_signals) {
      if (sig == "e") cols.push_back({"e_" + c.name + "_um", &t.e_um});
      if (sig == "u") cols.push_back({"u_" + c.name + "_a", &t.u_a});
      if (sig == "w" && c.learning) cols.push_back({"w_" + c.name + "_a", &t.w_a});
      if (sig == "s") cols.push_back({"s_" + c.name + "_um_per_s", &t.s});
      if (sig == "y") cols.push_back({"y_" + c.name + "_um", &t.y_um});
    }
  }
  return cols;
}

std::string runs_summary_json(const std::vector<analysis::RunSpec>& runs,
                              const std::vector<std::string>& run_summaries) {
  ojson top;
  ojson list = ojson::array();
  for (std::size_t i = 0; i < runs.size() && i < run_summaries.size(); ++i) {
    ojson one = ojson::parse(run_summaries[i]);
    if (top.empty()) {
      top["scenario"] = one["scenario"];
      for (const char* k : {"smlc_version", "schema_version", "seed"}) {
        if (one.contains(k)) top[k] = one[k];
      }
    }
    ojson entry;
    entry["name"] = runs[i].name;
    entry["overrides"] = runs[i].set;
    entry["folder"] = runs[i].name;
    for (auto it = one.begin(); it != one.end(); ++it) {
      if (it.key() != "scenario" && it.key() != "smlc_version" && it.key() != "schema_version") {
        entry[it.key()] = it.value();
      }
    }
    list.push_back(entry);
  }
  top["runs"] = list;
  return top.dump(2) + "\n";
}

namespace {

// timeseries.csv row by row into `emit` (a chunk of rows at a time: a long run's file is not
// held in memory whole when it goes to a file).
template <typename Emit>
void timeseries_rows(const analysis::RunResults& run, Emit&& emit) {
  const auto cols = timeseries_columns(run);
  std::string out = "t_s";
  for (const auto& c : cols) {
    out += ',';
    out += c.name;
  }
  out += "\n";
  constexpr std::size_t kChunk = 1 << 20;
  const std::vector<double>& t = run.sim.time_s;
  for (std::size_t k = 0; k < t.size(); ++k) {
    out += shortest(t[k]);
    for (const auto& c : cols) {
      out += ',';
      if (k < c.data->size()) out += shortest((*c.data)[k]);
    }
    out += '\n';
    if (out.size() >= kChunk) {
      emit(std::string_view(out));
      out.clear();
    }
  }
  emit(std::string_view(out));
}

}  // namespace

std::string timeseries_csv(const analysis::RunResults& run) {
  std::string all;
  timeseries_rows(run, [&](std::string_view chunk) { all += chunk; });
  return all;
}

std::string psd_csv(const analysis::RunResults& run) {
  std::vector<const analysis::ControllerOutcome*> with;
  for (const auto& c : run.controllers) {
    if (!c.psd.density.empty()) with.push_back(&c);
  }
  std::string out = "f_hz";
  for (const auto* c : with) {
    out += ",psd_";
    out += c->name;
    out += "_um2_per_hz";
  }
  out += "\n";
  if (with.empty()) return out;
  const auto& f = with.front()->psd.frequency_hz;
  for (std::size_t k = 0; k < f.size(); ++k) {
    out += shortest(f[k]);
    for (const auto* c : with) {
      out += ',';
      out += shortest(c->psd.density[k]);
    }
    out += "\n";
  }
  return out;
}

void write_results(const analysis::RunResults& run, const std::filesystem::path& dir,
                   const WriteOptions& options) {
  ensure_directory(dir);
  {
    AtomicFile f(dir / "timeseries.csv");
    timeseries_rows(run, [&](std::string_view chunk) { f.write(chunk); });
    f.commit();
  }
  write_file_atomic(dir / "psd.csv", psd_csv(run));
  write_mat_file(run, path_in(dir, run.info.name, ".mat"));
  write_file_atomic(dir / "summary.json", summary_json(run));
  if (options.plots) {
    const std::string d = dir.string();
    run_plot_script("plot_run.py", {"--dir", d, "--kind", "error"}, dir / "error.png");
    run_plot_script("plot_run.py", {"--dir", d, "--kind", "period_rms"}, dir / "period_rms.png");
    run_plot_script("plot_run.py", {"--dir", d, "--kind", "spectrum"}, dir / "spectrum.png");
  }
}

}  // namespace smlc::io
