#include "smlc/scenario/compare.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "smlc/io/results.hpp"
#include "smlc/kernel/peer_plugin.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::scenario {

namespace {

std::string kind_of(const ControllerConfig& c) {
  if (c.is_peer()) return c.peer;
  if (c.learning) return "smlc";
  return "baseline";
}

std::string list_text(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + io::shortest(v[i]);
  return out + "]";
}

std::string zeros_text(std::size_t n) { return list_text(std::vector<double>(n, 0.0)); }

// The resolved scenario reloaded with overrides (tuned gains kept: they are in the text).
Scenario variant(const Scenario& s, const std::vector<std::string>& overrides) {
  LoadOptions opt;
  opt.overrides = overrides;
  opt.check_closed_loop = false;  // a perturbed loop may be unstable: that is a result
  const std::filesystem::path base = s.source_file.empty()
                                         ? std::filesystem::path(".")
                                         : std::filesystem::path(s.source_file).parent_path();
  const LoadResult r = load_scenario_text(to_toml(s), "compare variant of " + s.name, base, opt);
  if (!r.ok()) {
    throw std::runtime_error("smlc compare: a variant of " + s.name + " cannot be loaded:\n" +
                             r.problems_text());
  }
  return *r.scenario;
}

std::vector<std::string> noise_free_overrides(const Scenario& s) {
  std::vector<std::string> o = {"disturbance.input_noise_std_a=0", "sensor.noise_std_um=0"};
  if (!s.flutter.empty()) o.push_back("flutter.gains=" + zeros_text(s.flutter.gains.size()));
  return o;
}

std::vector<std::string> noise_only_overrides(const Scenario& s) {
  std::vector<std::string> o = {
      "disturbance.bias_a=0",
      "disturbance.harmonic_amplitudes_a=" + zeros_text(s.disturbance.harmonic_orders.size())};
  if (!s.disturbance.rro_um.empty()) o.push_back("disturbance.rro_um=[]");
  if (!s.runout.harmonic_orders.empty()) {
    o.push_back("runout.harmonic_amplitudes_um=" + zeros_text(s.runout.harmonic_orders.size()));
  }
  if (!s.runout.table_um.empty()) {  // resolved inline in the variant's text
    o.push_back("runout.table_um=" + zeros_text(s.runout.table_um.size()));
  }
  return o;
}

std::vector<std::string> default_perturbation(const Scenario& s) {
  if (s.plant.type == "vcm") {
    return {"plant.k=" + io::shortest(1.25 * s.plant.vcm.gain),
            "plant.f1_hz=" + io::shortest(0.9 * s.plant.vcm.f1_hz),
            "plant.f2_hz=" + io::shortest(0.9 * s.plant.vcm.f2_hz)};
  }
  if (s.plant.type == "ieej_v1") {
    return {"plant.case=" + std::to_string(s.plant.ieej_case == 2 ? 1 : 2)};
  }
  return {};
}

// Per-period RMS of the PES (e + the sensor-side signals: what the learning controllers
// cancel; = e when the run has none), per controller of a run, complete periods only.
struct PesPeriods {
  double fs = 0, period = 0;
  std::vector<std::vector<double>> sum;  // per controller index, per period
  std::vector<std::vector<std::int64_t>> count;
  std::vector<std::string> names;
  void add(const sim::BlockView& v) {
    const auto c = static_cast<std::size_t>(v.controller);
    if (c >= sum.size()) {
      sum.resize(c + 1);
      count.resize(c + 1);
    }
    if (v.first_tick == 0) {  // a rerun of this controller
      sum[c].clear();
      count[c].clear();
    }
    std::int64_t j = static_cast<std::int64_t>(sum[c].size()) - 1;
    std::int64_t next = j < 0 ? 0 : sim::period_start_tick(fs, period, j + 1);
    for (std::size_t i = 0; i < v.pes_um.size(); ++i) {
      const std::int64_t k = v.first_tick + static_cast<std::int64_t>(i);
      while (k >= next) {
        ++j;
        sum[c].push_back(0.0);
        count[c].push_back(0);
        next = sim::period_start_tick(fs, period, j + 1);
      }
      sum[c].back() += v.pes_um[i] * v.pes_um[i];
      ++count[c].back();
    }
  }
  // Period RMS of controller index c (the last period only when complete).
  [[nodiscard]] std::vector<double> rms(std::size_t c, std::int64_t ticks) const {
    std::vector<double> out;
    if (c >= sum.size()) return out;
    for (std::size_t j = 0; j < sum[c].size(); ++j) {
      const std::int64_t want =
          sim::period_start_tick(fs, period, static_cast<std::int64_t>(j) + 1) -
          sim::period_start_tick(fs, period, static_cast<std::int64_t>(j));
      if (count[c][j] != want ||
          sim::period_start_tick(fs, period, static_cast<std::int64_t>(j) + 1) > ticks)
        break;
      out.push_back(std::sqrt(sum[c][j] / static_cast<double>(count[c][j])));
    }
    return out;
  }
};

// A run with the PES per period of every controller, by name.
struct PesRun {
  RunOutput out;
  std::map<std::string, std::vector<double>> pes;  // name -> period RMS of the PES
};

PesRun run_with_pes(const Scenario& s, const RunOptions& base) {
  PesPeriods acc;
  acc.fs = s.sample_rate_hz;
  acc.period = s.period_s();
  RunOptions ro = base;
  ro.on_block = [&acc](const sim::BlockView& v) { acc.add(v); };
  PesRun r;
  r.out = run_scenario(s, ro);
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    r.pes[s.controllers[i].name] = r.out.controllers[i].status == sim::RunStatus::kOk
                                       ? acc.rms(i, r.out.sim.ticks)
                                       : std::vector<double>{};
  }
  return r;
}

// The RMS of the PES over the last 3 complete periods.
std::optional<double> tail_pes(const PesRun& r, const std::string& name) {
  const auto it = r.pes.find(name);
  if (it == r.pes.end() || it->second.size() < 3) return std::nullopt;
  const auto& p = it->second;
  double sum = 0;
  for (std::size_t j = p.size() - 3; j < p.size(); ++j) sum += p[j] * p[j];
  return std::sqrt(sum / 3);
}

// The outcome of controller `name` in a run (the variants list the controllers in name order).
const ControllerOutcome& outcome(const RunOutput& r, const std::string& name) {
  for (const ControllerOutcome& o : r.controllers) {
    if (o.name == name) return o;
  }
  throw std::runtime_error("smlc compare: no controller " + name + " in a variant run");
}

std::optional<double> ratio(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a || !b || !(*b > 0)) return std::nullopt;
  return *a / *b;
}

// The kernel blocks of a chain (validated by the loader).
std::vector<LtiController<double>::Block> blocks_of(const sim::ControllerSpec& c) {
  std::vector<LtiController<double>::Block> out(c.blocks.size());
  for (std::size_t i = 0; i < c.blocks.size(); ++i) {
    const StateSpace& s = c.blocks[i].discrete;
    (void)out[i].init(s.A(), s.B(), s.C(), s.D(), c.blocks[i].rate_divisor);
  }
  return out;
}

// ns per step() of a controller on a fixed error signal: the best of 3 timing loops.
template <class Ctl>
double time_steps(Ctl& ctl, std::int64_t steps) {
  double best = 0;
  for (int rep = 0; rep < 3; ++rep) {
    ctl.reset();
    double sink = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (std::int64_t k = 0; k < steps; ++k) {
      const double e = 1e-3 * std::sin(1e-3 * static_cast<double>(k));
      sink += ctl.step(e).u;
    }
    const double ns =
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() /
        static_cast<double>(steps);
    if (!std::isfinite(sink)) return std::nan("");
    best = rep == 0 ? ns : std::min(best, ns);
  }
  return best;
}

// The timing loop and the learned-state bytes of controller spec c.
std::pair<double, std::size_t> cost(const sim::ControllerSpec& c, double dt, int substeps,
                                    bool timing, std::int64_t steps) {
  const auto blocks = blocks_of(c);
  double ns = 0;
  std::size_t bytes = 0;
  switch (c.kind) {
    case sim::ControllerKind::kPid: {
      PidController<double> k;
      (void)k.init(c.pid, dt);
      if (timing) ns = time_steps(k, steps);
      break;
    }
    case sim::ControllerKind::kSmlc: {
      auto k = std::make_unique<SlidingModeLearningController<double, 1>>();
      (void)k->init(c.smlc, dt);
      if (timing) ns = time_steps(*k, steps);
      bytes = k->coefficients().size() * sizeof(double);
      break;
    }
    case sim::ControllerKind::kLti: {
      LtiController<double> k;
      (void)k.init(blocks, substeps);
      if (timing) ns = time_steps(k, steps);
      break;
    }
    case sim::ControllerKind::kPlugin: {
      auto k = std::make_unique<LearningPlugin<double>>();
      (void)k->init(c.smlc, dt, blocks, substeps, c.inject, c.learn);
      if (timing) ns = time_steps(*k, steps);
      bytes = k->learner().coefficients().size() * sizeof(double);
      break;
    }
    case sim::ControllerKind::kRepetitive: {
      auto k = std::make_unique<RepetitivePeer>();
      (void)k->init(c.rc, dt, blocks, substeps, c.inject);
      if (timing) ns = time_steps(*k, steps);
      bytes = k->learner().memory_bytes();
      break;
    }
    case sim::ControllerKind::kAfc: {
      auto k = std::make_unique<AfcPeer>();
      (void)k->init(c.afc, dt, blocks, substeps, c.inject);
      if (timing) ns = time_steps(*k, steps);
      bytes = k->learner().memory_bytes();
      break;
    }
  }
  return {ns, bytes};
}

std::string tuning_text(const ControllerConfig& c) {
  char b[256];
  if (c.peer == "rc") {
    std::snprintf(b, sizeof b, "k_r %.4g A/um, lead %d, %s", c.rc.kr, c.rc.lead_samples,
                  c.rc.q_half_order == 0 ? "Q = 1"
                                         : ("Q " + std::to_string(2 * c.rc.q_half_order + 1) +
                                            " taps f_c " + io::shortest(c.rc.q_cutoff_hz) + " Hz")
                                               .c_str());
    return b;
  }
  if (c.peer == "afc") {
    std::string out = "harmonics";
    for (int i = 0; i < c.afc.count; ++i) {
      std::snprintf(b, sizeof b, " %d (mu %.3g, phi %.3g)",
                    c.afc.harmonics[static_cast<std::size_t>(i)].order,
                    c.afc.harmonics[static_cast<std::size_t>(i)].mu,
                    c.afc.harmonics[static_cast<std::size_t>(i)].phase_rad);
      out += b;
    }
    return out;
  }
  if (c.learning) {
    std::snprintf(b, sizeof b, "K_L %.4g, N %d, lead %d", c.smlc.KL, c.smlc.N, c.smlc.lead_samples);
    return b;
  }
  return c.is_lti() ? "lti " + c.block.design : "pd";
}

// sqrt(PSD / PSD_baseline) at the bins at least f0/4 from every multiple of f0: max, mean.
std::pair<std::optional<double>, std::optional<double>> waterbed(const analysis::Psd& p,
                                                                 const analysis::Psd& b,
                                                                 double f0) {
  if (p.density.empty() || p.density.size() != b.density.size()) return {};
  double mx = 0, sum = 0;
  int n = 0;
  for (std::size_t i = 0; i < p.density.size(); ++i) {
    const double f = p.frequency_hz[i];
    const double off = std::abs(f / f0 - std::round(f / f0));
    if (off < 0.25 || !(b.density[i] > 0)) continue;
    const double r = std::sqrt(p.density[i] / b.density[i]);
    if (!std::isfinite(r)) continue;
    mx = std::max(mx, r);
    sum += r;
    ++n;
  }
  if (n == 0) return {};
  return {mx, sum / n};
}

}  // namespace

CompareResult compare(const Scenario& s0, const CompareOptions& options) {
  Scenario s = s0;
  // The baseline: the first pd* or lti controller (the one the plug-ins sit on, when they do).
  std::string baseline;
  for (const ControllerConfig& c : s.controllers) {
    if (!c.learning && baseline.empty()) baseline = c.name;
  }
  for (const ControllerConfig& c : s.controllers) {
    if (c.is_plugin() && !c.feedback.empty()) {
      baseline = c.feedback;
      break;
    }
  }
  if (baseline.empty()) {
    throw std::invalid_argument("smlc compare: " + s.name +
                                " has no baseline (a pd* or lti controller) to compare against");
  }
  if (!options.controllers.empty()) {
    std::string names;
    for (const ControllerConfig& c : s.controllers) names += (names.empty() ? "" : ", ") + c.name;
    for (const std::string& n : options.controllers) {
      if (std::none_of(s.controllers.begin(), s.controllers.end(),
                       [&](const ControllerConfig& c) { return c.name == n; })) {
        throw std::invalid_argument("--controllers: \"" + n + "\": no such controller (" + s.name +
                                    " has " + names + ")");
      }
    }
    std::vector<ControllerConfig> kept;
    for (const ControllerConfig& c : s.controllers) {
      const bool named = std::find(options.controllers.begin(), options.controllers.end(),
                                   c.name) != options.controllers.end();
      if (named || c.name == baseline) kept.push_back(c);
    }
    s.controllers = kept;
  }
  // The baseline first.
  std::stable_partition(s.controllers.begin(), s.controllers.end(),
                        [&](const ControllerConfig& c) { return c.name == baseline; });
  CompareResult out;
  out.scenario = s.name;
  out.baseline = baseline;
  out.mismatch = options.mismatch;
  out.perturb = options.perturb.empty() ? default_perturbation(s) : options.perturb;

  RunOptions ro;
  ro.analyze = false;
  ro.psd = false;
  const RunOutput nominal = run_scenario(s, ro);
  const PesRun clean = run_with_pes(variant(s, noise_free_overrides(s)), ro);
  RunOptions with_psd = ro;
  with_psd.psd = true;
  const RunOutput noise = run_scenario(variant(s, noise_only_overrides(s)), with_psd);
  std::vector<PesRun> mism;
  for (double d : options.mismatch) {
    std::vector<std::string> o = noise_free_overrides(s);
    o.push_back("disturbance.f0_hz=" + io::shortest(s.disturbance.f0_hz * (1 + d)));
    // A table of one value per sector needs whole samples per period: left out off-period (the
    // runout's harmonics follow f0).
    if (!s.runout.table_um.empty()) o.push_back("runout.table_um=[]");
    mism.push_back(run_with_pes(variant(s, o), ro));
  }
  std::optional<PesRun> pert;
  if (!out.perturb.empty()) {
    std::vector<std::string> o = noise_free_overrides(s);
    o.insert(o.end(), out.perturb.begin(), out.perturb.end());
    pert = run_with_pes(variant(s, o), ro);
  }
  const sim::SimulationSpec spec = simulation_spec(s);
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    const ControllerConfig& c = s.controllers[i];
    CompareRow row;
    row.name = c.name;
    row.kind = kind_of(c);
    row.tuning = tuning_text(c);
    const ControllerOutcome& on = outcome(nominal, c.name);
    const ControllerOutcome& oc = outcome(clean.out, c.name);
    row.status = to_string(on.status);
    const std::vector<double>& pr = clean.pes.at(c.name);
    if (!pr.empty() && oc.status == sim::RunStatus::kOk) {
      row.periods_to_10pct = analysis::periods_below(pr, 0.1 * pr.front());
      row.periods_to_1pct = analysis::periods_below(pr, 0.01 * pr.front());
    }
    out.period_rms_um.push_back(pr);
    row.residual_rms_um = tail_pes(clean, c.name);
    row.steady_rms_um = on.metrics.steady_rms_um;
    if (on.metrics.repeatable) {
      row.rpe_pp_um = on.metrics.repeatable->rpe_pp;
      row.nrpe_3sigma_um = on.metrics.repeatable->nrpe_3sigma;
    } else {
      row.rpe_pp_um = on.metrics.rpe_peak_to_peak_um;
      row.nrpe_3sigma_um = on.metrics.nrpe_3sigma_um;
    }
    const auto [mx, mean] =
        waterbed(outcome(noise, c.name).psd, outcome(noise, baseline).psd, s.disturbance.f0_hz);
    row.s_ratio_max = mx;
    row.s_ratio_mean = mean;
    for (const PesRun& m : mism) {
      row.mismatch.push_back(ratio(tail_pes(m, c.name), tail_pes(m, baseline)));
    }
    if (pert) row.perturbed = ratio(tail_pes(*pert, c.name), tail_pes(*pert, baseline));
    const auto [ns, bytes] = cost(spec.controllers[i], 1.0 / s.sample_rate_hz, s.plant.substeps,
                                  options.timing, std::max<std::int64_t>(options.timing_steps, 1));
    row.ns_per_step = ns;
    row.state_bytes = bytes;
    out.rows.push_back(row);
  }
  return out;
}

namespace {

std::string opt_text(const std::optional<double>& v, const char* fmt = "%.4g") {
  if (!v) return "-";
  char b[64];
  std::snprintf(b, sizeof b, fmt, *v);
  return b;
}
std::string opt_int(const std::optional<int>& v) { return v ? std::to_string(*v) : "-"; }
std::string csv_num(const std::optional<double>& v) { return v ? io::shortest(*v) : ""; }
std::string pct(double d) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", 100 * d);
  return b;
}

}  // namespace

std::string compare_table(const CompareResult& r) {
  std::ostringstream o;
  o << "smlc compare " << r.scenario << " (baseline " << r.baseline << ")\n";
  char b[512];
  std::snprintf(b, sizeof b, "%-12s %-8s %5s %5s %10s %10s %10s %9s %9s", "controller", "kind",
                "p10%", "p1%", "resid_um", "RPEpp_um", "NRPE3s_um", "S/Sb_max", "S/Sb_mean");
  o << b;
  for (double d : r.mismatch) {
    std::snprintf(b, sizeof b, " %9s", ("T+" + pct(d) + "%").c_str());
    o << b;
  }
  std::snprintf(b, sizeof b, " %9s %9s %8s\n", "perturbed", "bytes", "ns/step");
  o << b;
  for (const CompareRow& x : r.rows) {
    std::snprintf(b, sizeof b, "%-12s %-8s %5s %5s %10s %10s %10s %9s %9s", x.name.c_str(),
                  x.kind.c_str(), opt_int(x.periods_to_10pct).c_str(),
                  opt_int(x.periods_to_1pct).c_str(), opt_text(x.residual_rms_um).c_str(),
                  opt_text(x.rpe_pp_um).c_str(), opt_text(x.nrpe_3sigma_um).c_str(),
                  opt_text(x.s_ratio_max, "%.3f").c_str(),
                  opt_text(x.s_ratio_mean, "%.3f").c_str());
    o << b;
    for (const auto& m : x.mismatch) {
      std::snprintf(b, sizeof b, " %9s", opt_text(m, "%.3g").c_str());
      o << b;
    }
    std::snprintf(b, sizeof b, " %9s %9zu %8.1f\n", opt_text(x.perturbed, "%.3g").c_str(),
                  x.state_bytes, x.ns_per_step);
    o << b;
  }
  o << "tuning:";
  for (const CompareRow& x : r.rows) o << "\n  " << x.name << ": " << x.tuning;
  o << "\np10%, p1%: periods to 10 %, 1 % of period 1's PES RMS and resid: PES RMS of the "
       "last 3 periods, noise-free; RPEpp, NRPE3s: with the scenario's noise; S/Sb: "
       "|S|/|S_baseline| "
       "between harmonics (noise-only run); T+d%: resid / the baseline's with the disturbance "
       "frequency off by d %; perturbed: the same on ";
  std::string p;
  for (const auto& x : r.perturb) p += (p.empty() ? "" : ", ") + x;
  o << (p.empty() ? std::string("(none)") : p) << "; ns/step: machine-dependent\n";
  return o.str();
}

std::string compare_csv(const CompareResult& r) {
  std::ostringstream o;
  o << "controller,kind,status,periods_to_10pct,periods_to_1pct,residual_rms_um,steady_rms_um,"
       "rpe_pp_um,nrpe_3sigma_um,s_ratio_max,s_ratio_mean";
  for (double d : r.mismatch) o << ",mismatch_" << pct(d) << "pct";
  o << ",perturbed,state_bytes\n";
  for (const CompareRow& x : r.rows) {
    o << x.name << "," << x.kind << "," << x.status << ","
      << (x.periods_to_10pct ? std::to_string(*x.periods_to_10pct) : "") << ","
      << (x.periods_to_1pct ? std::to_string(*x.periods_to_1pct) : "") << ","
      << csv_num(x.residual_rms_um) << "," << csv_num(x.steady_rms_um) << ","
      << csv_num(x.rpe_pp_um) << "," << csv_num(x.nrpe_3sigma_um) << "," << csv_num(x.s_ratio_max)
      << "," << csv_num(x.s_ratio_mean);
    for (const auto& m : x.mismatch) o << "," << csv_num(m);
    o << "," << csv_num(x.perturbed) << "," << x.state_bytes << "\n";
  }
  return o.str();
}

std::string compare_json(const CompareResult& r) {
  using ojson = nlohmann::ordered_json;
  auto opt = [](const std::optional<double>& v) { return v ? ojson(*v) : ojson(nullptr); };
  ojson o;
  o["scenario"] = r.scenario;
  o["baseline"] = r.baseline;
  o["mismatch"] = r.mismatch;
  o["perturb"] = r.perturb;
  ojson rows = ojson::array();
  ojson timing = ojson::object();
  for (const CompareRow& x : r.rows) {
    ojson j;
    j["controller"] = x.name;
    j["kind"] = x.kind;
    j["status"] = x.status;
    j["tuning"] = x.tuning;
    j["periods_to_10pct"] = x.periods_to_10pct ? ojson(*x.periods_to_10pct) : ojson(nullptr);
    j["periods_to_1pct"] = x.periods_to_1pct ? ojson(*x.periods_to_1pct) : ojson(nullptr);
    j["residual_rms_um"] = opt(x.residual_rms_um);
    j["steady_rms_um"] = opt(x.steady_rms_um);
    j["rpe_pp_um"] = opt(x.rpe_pp_um);
    j["nrpe_3sigma_um"] = opt(x.nrpe_3sigma_um);
    j["s_ratio_max"] = opt(x.s_ratio_max);
    j["s_ratio_mean"] = opt(x.s_ratio_mean);
    ojson m = ojson::array();
    for (const auto& v : x.mismatch) m.push_back(opt(v));
    j["mismatch"] = m;
    j["perturbed"] = opt(x.perturbed);
    j["state_bytes"] = x.state_bytes;
    rows.push_back(j);
    timing[x.name] = std::isfinite(x.ns_per_step) ? ojson(x.ns_per_step) : ojson(nullptr);
  }
  o["rows"] = rows;
  o["timing_machine_dependent"] = {{"ns_per_step", timing}};
  return o.dump(2) + "\n";
}

std::string compare_periods_csv(const CompareResult& r) {
  std::ostringstream o;
  o << "period";
  for (const CompareRow& x : r.rows) o << "," << x.name;
  o << "\n";
  std::size_t n = 0;
  for (const auto& p : r.period_rms_um) n = std::max(n, p.size());
  for (std::size_t j = 0; j < n; ++j) {
    o << (j + 1);
    for (const auto& p : r.period_rms_um) o << "," << (j < p.size() ? io::shortest(p[j]) : "");
    o << "\n";
  }
  return o.str();
}

std::string compare_cases_table(const std::vector<CompareResult>& cases,
                                const std::string& labels) {
  if (cases.empty()) return "";
  const CompareResult& first = cases.front();
  std::ostringstream o;
  o << "smlc compare " << first.scenario << ": " << cases.size() << " cases (" << labels
    << "), over the cases: median, min, max\n";
  std::vector<std::string> heads{"resid_um",  "resid/b", "RPEpp_um", "RPE/b",
                                 "NRPE3s_um", "NRPE/b",  "S/Sb_max"};
  for (double d : first.mismatch) heads.push_back("T+" + pct(d) + "%");
  heads.push_back("perturbed");
  char b[512];
  std::snprintf(b, sizeof b, "%-12s %-6s", "controller", "");
  o << b;
  for (const auto& h : heads) {
    std::snprintf(b, sizeof b, " %10s", h.c_str());
    o << b;
  }
  o << "\n";
  std::string notes;
  const auto ratio = [](const std::optional<double>& x, const std::optional<double>& base) {
    return x && base && *base != 0 ? std::optional<double>(*x / *base) : std::nullopt;
  };
  for (std::size_t r = 0; r < first.rows.size(); ++r) {
    const std::string& name = first.rows[r].name;
    std::vector<std::vector<double>> col(heads.size());
    std::vector<std::size_t> absent(heads.size(), 0);
    for (const CompareResult& c : cases) {
      const CompareRow* x = nullptr;
      for (const CompareRow& y : c.rows) {
        if (y.name == name) x = &y;
      }
      std::vector<std::optional<double>> v(heads.size());
      if (x && !c.rows.empty()) {
        const CompareRow& base = c.rows.front();
        v[0] = x->residual_rms_um;
        v[1] = ratio(x->residual_rms_um, base.residual_rms_um);
        v[2] = x->rpe_pp_um;
        v[3] = ratio(x->rpe_pp_um, base.rpe_pp_um);
        v[4] = x->nrpe_3sigma_um;
        v[5] = ratio(x->nrpe_3sigma_um, base.nrpe_3sigma_um);
        v[6] = x->s_ratio_max;
        for (std::size_t m = 0; m < first.mismatch.size() && m < x->mismatch.size(); ++m) {
          v[7 + m] = x->mismatch[m];
        }
        v.back() = x->perturbed;
      }
      for (std::size_t k = 0; k < heads.size(); ++k) {
        if (v[k] && std::isfinite(*v[k])) {
          col[k].push_back(*v[k]);
        } else {
          ++absent[k];
        }
      }
    }
    for (auto& c : col) std::sort(c.begin(), c.end());
    const char* stat[3] = {"median", "min", "max"};
    for (int st = 0; st < 3; ++st) {
      std::snprintf(b, sizeof b, "%-12s %-6s", st == 0 ? name.c_str() : "", stat[st]);
      o << b;
      for (const auto& c : col) {
        std::optional<double> v;
        if (!c.empty()) {
          const std::size_t n = c.size();
          v = st == 1   ? c.front()
              : st == 2 ? c.back()
                        : (n % 2 ? c[n / 2] : 0.5 * (c[n / 2 - 1] + c[n / 2]));
        }
        std::snprintf(b, sizeof b, " %10s", opt_text(v).c_str());
        o << b;
      }
      o << "\n";
    }
    for (std::size_t k = 0; k < heads.size(); ++k) {
      if (absent[k] == 0) continue;
      notes += "  " + name + ": " + heads[k] + " absent in " + std::to_string(absent[k]) + " of " +
               std::to_string(cases.size()) + " cases\n";
    }
  }
  o << "x/b: the value over the same case's baseline (" << first.baseline
    << "); the other columns as in each case's table\n";
  if (!notes.empty()) o << "left out of the statistics ('-': not measured or diverged):\n" << notes;
  return o.str();
}

}  // namespace smlc::scenario
