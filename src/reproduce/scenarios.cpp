// Paper scenario files (base + [[runs]]), running them on a pool of threads, writing results.
#include <toml++/toml.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "smlc/analysis/loop_response.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/results.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/reproduce/reproduce.hpp"

namespace smlc::reproduce {
namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

const std::vector<std::string>& paper_scenario_ids() {
  static const std::vector<std::string> ids = {"fig2to4", "fig5",  "fig6",  "fig7",
                                               "fig8",    "fig12", "fig13", "sec4"};
  return ids;
}

namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

bool is_runs_header(const std::string& line) {
  const std::string t = trim(line);
  if (t.rfind("[[", 0) != 0) return false;
  const auto close = t.find("]]");
  return close != std::string::npos && trim(t.substr(2, close - 2)) == "runs";
}

}  // namespace

PaperScenarioFile read_paper_scenario(const fs::path& file) {
  PaperScenarioFile f;
  f.path = file;
  f.id = file.stem().string();
  const std::string text = io::read_text_file(file);
  // Split at the first [[runs]] line: the base keeps its line numbers for the loader.
  std::size_t pos = 0, split = text.size();
  while (pos < text.size()) {
    const auto eol = text.find('\n', pos);
    const std::string line = text.substr(pos, eol == std::string::npos ? eol : eol - pos);
    if (is_runs_header(line)) {
      split = pos;
      break;
    }
    if (eol == std::string::npos) break;
    pos = eol + 1;
  }
  f.base_text = text.substr(0, split);
  if (split == text.size()) return f;
  const std::string label = file.string();
  toml::table tail;
  try {
    tail = toml::parse(text.substr(split), label);
  } catch (const toml::parse_error& e) {
    std::ostringstream o;
    o << label << ": runs: cannot parse the [[runs]] part: " << e.description();
    throw std::invalid_argument(o.str());
  }
  for (const auto& [k, v] : tail) {
    if (k.str() != "runs") {
      throw std::invalid_argument(label + ": " + std::string(k.str()) +
                                  ": unknown key after [[runs]]: the [[runs]] tables must come "
                                  "last (scenario keys go before them)");
    }
  }
  const toml::array* runs = tail["runs"].as_array();
  if (!runs) throw std::invalid_argument(label + ": runs: must be an array of tables [[runs]]");
  f.has_runs = true;
  std::set<std::string> names;
  int index = 0;
  for (const toml::node& n : *runs) {
    ++index;
    const std::string key = "runs[" + std::to_string(index) + "]";
    const toml::table* t = n.as_table();
    if (!t) throw std::invalid_argument(label + ": " + key + ": must be a table");
    RunDefinition r;
    const auto name = (*t)["name"].value<std::string>();
    if (!name || name->empty()) {
      throw std::invalid_argument(label + ": " + key +
                                  ".name: required, a non-empty string (the run's folder)");
    }
    if (name->find_first_of("/\\ ") != std::string::npos || *name == "." || *name == "..") {
      throw std::invalid_argument(label + ": " + key + ".name = \"" + *name +
                                  "\": must be a plain folder name (no /, \\ or spaces)");
    }
    if (!names.insert(*name).second) {
      throw std::invalid_argument(label + ": " + key + ".name = \"" + *name +
                                  "\": duplicate run name");
    }
    r.name = *name;
    for (const auto& [k, v] : *t) {
      if (k.str() != "name" && k.str() != "set") {
        throw std::invalid_argument(label + ": " + key + "." + std::string(k.str()) +
                                    ": unknown key (a run has name and set)");
      }
    }
    if (const toml::node_view set = (*t)["set"]; set) {
      const toml::array* a = set.as_array();
      if (!a) {
        throw std::invalid_argument(label + ": " + key +
                                    ".set: must be an array of \"key=value\" strings");
      }
      for (const toml::node& s : *a) {
        const auto str = s.value<std::string>();
        if (!str) {
          throw std::invalid_argument(label + ": " + key +
                                      ".set: every entry must be a \"key=value\" string");
        }
        r.overrides.push_back(*str);
      }
    }
    f.runs.push_back(std::move(r));
  }
  if (f.runs.empty()) throw std::invalid_argument(label + ": runs: at least one [[runs]] table");
  return f;
}

scenario::LoadResult load_run(const PaperScenarioFile& f, const RunDefinition& r) {
  scenario::LoadOptions o;
  o.overrides = r.overrides;
  return scenario::load_scenario_text(f.base_text, f.path.string(), f.path.parent_path(), o);
}

const RunResult* find_run(const ScenarioResult& s, const std::string& name) {
  for (const auto& r : s.runs) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

const scenario::ControllerOutcome* find_controller(const RunResult& r, const std::string& name) {
  for (const auto& c : r.output.controllers) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

void basis_tables(const scenario::Scenario& s, ScenarioResult& out, int points) {
  const scenario::ControllerConfig* learner = nullptr;
  for (const auto& c : s.controllers) {
    if (c.learning) learner = &c;
  }
  if (!learner) {
    throw std::invalid_argument(s.source_file +
                                ": controllers: fig2to4 needs a learning controller (smlc*)");
  }
  SmlcConfig cfg = learner->smlc;
  SlidingModeLearningController<double> k;
  if (k.init(cfg, s.sample_time_s()) != InitStatus::kOk) {
    throw std::invalid_argument(s.source_file + ": controllers." + learner->name +
                                ": the kernel refused the configuration");
  }
  const int n = cfg.N;
  const double T = cfg.period_s;
  const double h = T / n;
  const double sp = cfg.sp_s;
  std::ostringstream shape, approx, kern, reg;
  // Fig. 2: Phi_0 .. Phi_N on [0, T] (Phi_0 and Phi_N are one periodic hat).
  shape << "t_s";
  for (int i = 0; i <= n; ++i) shape << ",phi_" << i;
  shape << "\n";
  // Fig. 3: an influence function (Eq. 23's shape) and its N-hat interpolant.
  const auto influence = [&](double t) {
    const double th = 2 * std::numbers::pi * t / T;
    return 0.1 + std::sin(th) + 0.5 * std::sin(2 * th) + 0.25 * std::sin(4 * th);
  };
  approx << "t_s,influence,approximation\n";
  // Fig. 4: the kernel Ker(t, tau) over tau at three positions, and z_i(t) over t.
  const double t1 = 0.25 * sp, t2 = 0.5 * T, t3 = T - 0.25 * sp;
  kern << "tau_s,ker_t1,ker_t2,ker_t3\n";
  reg << "t_s";
  for (int i = 0; i < n; ++i) reg << ",z_" << i;
  reg << "\n";
  const double a = 0.5 * sp;  // half-width
  const auto kernel = [&](double t, double tau) {
    // Periodic distance; unit area (1/s) for sp > 0.
    double d = std::fmod(std::abs(tau - t), T);
    d = std::min(d, T - d);
    return a > 0 && d < a ? (a - d) / (a * a) : 0.0;
  };
  std::vector<int> idx(static_cast<std::size_t>(k.active_count()));
  std::vector<double> z(idx.size());
  for (int p = 0; p < points; ++p) {
    const double f = static_cast<double>(p) / (points - 1);
    const double t = f * T;
    shape << io::shortest(t);
    for (int i = 0; i <= n; ++i) shape << "," << io::shortest(basis::hat(t / h - i));
    shape << "\n";
    double sum = 0;
    for (int i = 0; i <= n; ++i) sum += influence(i * h) * basis::hat(t / h - i);
    approx << io::shortest(t) << "," << io::shortest(influence(t)) << "," << io::shortest(sum)
           << "\n";
    kern << io::shortest(t) << "," << io::shortest(kernel(t1, t)) << ","
         << io::shortest(kernel(t2, t)) << "," << io::shortest(kernel(t3, t)) << "\n";
    std::vector<double> row(static_cast<std::size_t>(n), 0.0);
    const int count = k.regressor(f < 1 ? f : 0.0, idx, z);
    for (int c = 0; c < count; ++c) row[static_cast<std::size_t>(idx[c])] += z[c];
    reg << io::shortest(t);
    for (double v : row) reg << "," << io::shortest(v);
    reg << "\n";
  }
  out.basis_shape_csv = shape.str();
  out.basis_approx_csv = approx.str();
  out.basis_kernel_csv = kern.str();
  out.basis_regressor_csv = reg.str();
}

void predict_run(scenario::RunOutput& output) {
  const scenario::Scenario& s = output.scenario;
  for (std::size_t i = 0; i < s.controllers.size() && i < output.controllers.size(); ++i) {
    const scenario::ControllerConfig& c = s.controllers[i];
    if (!c.learning) continue;
    scenario::ControllerOutcome& o = output.controllers[i];
    try {
      analysis::ConvergenceInputs in = scenario::convergence_inputs(s, c);
      in.frequency_grid_points = 2000;
      o.convergence = analysis::analyze_convergence(in);
      const analysis::ConvergenceReport& r = *o.convergence;
      if (r.verdict == analysis::Verdict::kUndetermined) {
        output.warnings.push_back("controllers." + c.name +
                                  ": convergence not determined (no verdict): " + r.exact.accuracy);
      }
      if (r.verdict == analysis::Verdict::kDiverges ||
          r.verdict == analysis::Verdict::kFeedbackUnstable) {
        std::ostringstream w;
        w << "controllers." << c.name << ": predicted to diverge: convergence factor "
          << r.exact.factor_per_period
          << " per period (Q = 0, unquantised linearisation), phase limit "
          << r.frequency.phase_limit_hz << " Hz";
        for (const auto& h : r.hints) w << "; " << h;
        output.warnings.push_back(w.str());
      }
    } catch (const std::exception& e) {
      o.convergence_error = e.what();
      output.warnings.push_back("controllers." + c.name +
                                ": convergence analysis not available: " + e.what());
    }
  }
}

double phase_distance_to_minus_180_deg(double phase_deg) {
  // Distance of phase_deg to the nearest -180 + 360 k: wrap phase + 180 into (-180, 180].
  double d = std::fmod(phase_deg + 180.0, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d <= -180.0) d += 360.0;
  return std::abs(d);
}

void pd_loop_margins(const scenario::Scenario& s, RunResult& r) {
  for (const auto& c : s.controllers) {
    if (c.name != "pd") continue;
    // scenario_response: L = C(z) loop_plant(s), where loop_plant already holds the sensor
    // delay z^-D (it must not be added a second time).
    const StateSpace loop = scenario::scenario_response(s, c.name, analysis::Response::kLoop);
    r.pd_margins = stability_margins(loop, 0.0, 0.999 * 0.5 * s.sample_rate_hz, 4000);
    const std::vector<double>& fc = r.pd_margins->crossings_hz;
    r.pd_crossing_margins.clear();
    if (fc.empty()) continue;
    Vector f(static_cast<Eigen::Index>(fc.size()));
    for (std::size_t i = 0; i < fc.size(); ++i) f[static_cast<Eigen::Index>(i)] = fc[i];
    const ComplexVector l = frequency_response(loop, f);
    r.pd_phase_margin_deg = kInfinity;
    for (std::size_t i = 0; i < fc.size(); ++i) {
      RunResult::Crossing x;
      x.frequency_hz = fc[i];
      x.phase_deg = std::arg(l[static_cast<Eigen::Index>(i)]) * 180.0 / std::numbers::pi;
      x.margin_deg = phase_distance_to_minus_180_deg(x.phase_deg);
      if (x.margin_deg < r.pd_phase_margin_deg) {
        r.pd_phase_margin_deg = x.margin_deg;
        r.pd_phase_margin_hz = x.frequency_hz;
      }
      r.pd_crossing_margins.push_back(x);
    }
    r.pd_first_crossing_phase_margin_deg = r.pd_crossing_margins.front().margin_deg;
  }
}

namespace {

struct Job {
  std::size_t scenario = 0;
  std::size_t run = 0;
  bool full_error = false;  ///< keep every sample of e (needs_full_error)
  scenario::Scenario resolved;
  double cost = 0;  ///< estimated work (ticks x controllers), for scheduling
};

// What decides a run's outcome: the resolved configuration without its name, description and
// file, and without the seed when no signal of the simulator's spec draws random numbers (the
// seed only seeds their noise streams): fig12's runs then are two of fig13's.
std::string outcome_key(const scenario::Scenario& s) {
  scenario::Scenario c = s;
  c.name.clear();
  c.description.clear();
  c.source_file.clear();
  const sim::SimulationSpec spec = scenario::simulation_spec(s);
  if (spec.input_disturbance.noises.empty() && spec.measurement.noises.empty() &&
      spec.reference.noises.empty()) {
    c.seed = 0;
  }
  return scenario::to_json(c);
}

bool needs_allow(const RunDefinition& r) {
  for (const auto& o : r.overrides) {
    std::string k = o.substr(0, o.find('='));
    if (trim(k) == "allow_undersampled_basis") return true;
  }
  return false;
}

RunResult execute(const Job& job, const RunDefinition& def) {
  RunResult r;
  r.name = def.name;
  r.overrides = def.overrides;
  scenario::RunOptions o;
  o.analyze = false;  // predict_run: the same analysis with a coarser (refined) phase scan
  r.output = scenario::run_scenario(job.resolved, o);
  if (job.full_error) {
    // The same deterministic run (same seed, same noise samples) recording e at every tick.
    scenario::Scenario full = job.resolved;
    full.record.decimation = 1;
    full.record.signals = {"e"};
    scenario::RunOptions fo;
    fo.analyze = false;
    fo.psd = false;
    const scenario::RunOutput f = scenario::run_scenario(full, fo);
    for (const auto& c : f.sim.controllers) r.full_error_um[c.name] = c.trace.e_um;
  }
  predict_run(r.output);
  pd_loop_margins(job.resolved, r);
  return r;
}

}  // namespace

bool needs_full_error(const std::string& id) { return id == "fig7"; }

std::vector<ScenarioResult> run_paper_scenarios(const ReproduceOptions& options) {
  std::vector<std::string> ids;
  for (const std::string& id : paper_scenario_ids()) {
    if (options.only.empty() ||
        std::find(options.only.begin(), options.only.end(), id) != options.only.end()) {
      ids.push_back(id);
    }
  }
  for (const std::string& o : options.only) {
    if (std::find(paper_scenario_ids().begin(), paper_scenario_ids().end(), o) ==
        paper_scenario_ids().end()) {
      std::string all;
      for (const auto& id : paper_scenario_ids()) all += (all.empty() ? "" : ", ") + id;
      throw std::invalid_argument("--only: unknown scenario \"" + o + "\" (one of " + all + ")");
    }
  }
  std::vector<PaperScenarioFile> files;
  std::vector<ScenarioResult> results;
  std::vector<Job> jobs;
  std::string errors;
  for (const std::string& id : ids) {
    PaperScenarioFile f = read_paper_scenario(options.scenarios_dir / (id + ".toml"));
    if (!f.has_runs) f.runs.push_back({f.id, {}});
    ScenarioResult sr;
    sr.id = id;
    sr.file = f.path;
    sr.has_runs = f.has_runs;
    sr.runs.resize(f.runs.size());
    for (std::size_t i = 0; i < f.runs.size(); ++i) {
      const RunDefinition& def = f.runs[i];
      scenario::LoadResult lr = load_run(f, def);
      for (const auto& p : lr.problems) {
        if (!p.is_error()) sr.warnings.push_back(def.name + ": " + p.to_string());
      }
      if (!lr.ok()) {
        errors += lr.problems_text();
        continue;
      }
      RunResult& rr = sr.runs[i];
      rr.name = def.name;
      rr.overrides = def.overrides;
      if (needs_allow(def)) {
        RunDefinition strict = def;
        strict.overrides.push_back("allow_undersampled_basis=false");
        const scenario::LoadResult refused = load_run(f, strict);
        if (!refused.ok()) rr.refused_without_allow = refused.problems_text();
      }
      if (id == "fig2to4") {
        basis_tables(*lr.scenario, sr);
        rr.output.scenario = *lr.scenario;
        continue;
      }
      Job j;
      j.scenario = results.size();
      j.run = i;
      j.full_error = needs_full_error(id);
      j.resolved = *lr.scenario;
      j.cost = static_cast<double>(j.resolved.ticks()) *
               static_cast<double>(j.resolved.controllers.size());
      jobs.push_back(std::move(j));
    }
    files.push_back(std::move(f));
    results.push_back(std::move(sr));
  }
  if (!errors.empty()) throw std::invalid_argument(errors);

  // A run with the outcome of an earlier run (outcome_key) is a copy of it: fig6's is fig5's,
  // fig13's 1 Hz runs are fig12's.
  std::map<std::size_t, std::size_t> reuse;  // job index -> the earlier job it copies
  {
    std::map<std::string, std::size_t> first;  // configuration -> first job with it
    for (std::size_t a = 0; a < jobs.size(); ++a) {
      const auto [it, fresh] = first.emplace(outcome_key(jobs[a].resolved), a);
      if (!fresh) reuse[a] = it->second;
    }
  }
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (!reuse.count(i)) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return jobs[x].cost > jobs[y].cost; });
  // Per scenario: runs still to come, the scenarios it copies runs from, whether reported.
  std::vector<int> remaining(results.size(), 0);
  std::vector<std::set<std::size_t>> sources(results.size());
  std::vector<char> reported(results.size(), 0);
  for (const Job& j : jobs) ++remaining[j.scenario];
  for (const auto& [a, b] : reuse) {
    if (jobs[b].scenario != jobs[a].scenario) sources[jobs[a].scenario].insert(jobs[b].scenario);
  }
  // Under `mu`: a finished job completes its scenario's run and those of its copies; complete
  // scenarios are reported in report order once their sources are (sources come earlier).
  const auto complete = [&](std::size_t job_index) {
    --remaining[jobs[job_index].scenario];
    for (const auto& [a, b] : reuse) {
      if (b != job_index) continue;
      const Job& to = jobs[a];
      const Job& from = jobs[b];
      ScenarioResult& dst = results[to.scenario];
      const ScenarioResult& src = results[from.scenario];
      const RunDefinition& def = files[to.scenario].runs[to.run];
      RunResult copy = src.runs[from.run];
      copy.name = def.name;
      copy.overrides = def.overrides;
      copy.refused_without_allow = dst.runs[to.run].refused_without_allow;
      copy.output.scenario = to.resolved;
      copy.reused_from = src.has_runs ? src.id + "/" + src.runs[from.run].name : src.id;
      if (!dst.has_runs) dst.reused_from = src.id;
      dst.runs[to.run] = std::move(copy);
      --remaining[to.scenario];
      if (options.progress) {
        options.progress((dst.has_runs ? dst.id + "/" + def.name : dst.id) + " (reuses " +
                             dst.runs[to.run].reused_from + "'s run)",
                         0.0);
      }
    }
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (reported[i] || remaining[i] > 0) continue;
      bool ready = true;
      for (std::size_t from : sources[i]) ready = ready && reported[from];
      if (!ready) continue;
      ScenarioResult& sr = results[i];
      for (const RunResult& r : sr.runs) {
        for (const auto& w : r.output.warnings) {
          sr.warnings.push_back((sr.has_runs ? r.name + ": " : std::string()) + w);
        }
      }
      reported[i] = 1;
      if (options.scenario_done) options.scenario_done(sr);
    }
  };
  int threads =
      options.jobs > 0 ? options.jobs : static_cast<int>(std::thread::hardware_concurrency());
  threads = std::clamp(threads, 1, static_cast<int>(std::max<std::size_t>(order.size(), 1)));
  std::atomic<std::size_t> next{0};
  std::mutex mu;
  std::vector<std::string> failures;
  const auto report_failure = [&](const std::string& what) {
    std::lock_guard<std::mutex> lock(mu);
    failures.push_back(what);
  };
  // Scenarios without simulations (fig2to4) are complete before the pool starts.
  if (options.runs_start) options.runs_start();
  try {
    for (std::size_t i = 0; i < results.size(); ++i) {
      if (remaining[i] == 0 && !reported[i]) {
        reported[i] = 1;
        if (options.scenario_done) options.scenario_done(results[i]);
      }
    }
  } catch (const std::exception& e) {
    failures.push_back(e.what());
  }
  auto worker = [&] {
    while (true) {
      const std::size_t k = next.fetch_add(1);
      if (k >= order.size()) return;
      const Job& job = jobs[order[k]];
      const RunDefinition& def = files[job.scenario].runs[job.run];
      const auto t0 = std::chrono::steady_clock::now();
      RunResult r;
      try {
        r = execute(job, def);
      } catch (const std::exception& e) {
        report_failure(results[job.scenario].id + "/" + def.name + ": " + e.what());
        continue;
      }
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard<std::mutex> lock(mu);
      r.refused_without_allow = results[job.scenario].runs[job.run].refused_without_allow;
      results[job.scenario].runs[job.run] = std::move(r);
      results[job.scenario].wall_s += wall;
      if (options.progress) {
        const ScenarioResult& sr = results[job.scenario];
        options.progress(sr.has_runs ? sr.id + "/" + def.name : sr.id, wall);
      }
      try {
        complete(order[k]);
      } catch (const std::exception& e) {  // from scenario_done (writing the results)
        failures.push_back(e.what());
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (!failures.empty()) {
    std::string all;
    for (const auto& f : failures) all += f + "\n";
    throw std::runtime_error(all);
  }
  return results;
}

ScenarioResult run_paper_scenario(const fs::path& file) {
  ReproduceOptions o;
  o.scenarios_dir = file.parent_path();
  o.only = {file.stem().string()};
  o.jobs = 1;
  std::vector<ScenarioResult> r = run_paper_scenarios(o);
  return std::move(r.front());
}

std::string round_csv_numbers(std::string_view csv, int significant_digits) {
  std::string out;
  out.reserve(csv.size());
  const std::size_t header_end = std::min(csv.size(), csv.find('\n'));
  out.append(csv.substr(0, header_end));
  std::size_t pos = header_end;
  char buf[64];
  while (pos < csv.size()) {
    const char sep = csv[pos];  // ',' or '\n' before the cell
    out.push_back(sep);
    const std::size_t end = std::min(csv.size(), csv.find_first_of(",\n", pos + 1));
    const std::string_view cell = csv.substr(pos + 1, end - pos - 1);
    pos = end;
    double v = 0;
    const auto parsed = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (cell.empty() || parsed.ec != std::errc() || parsed.ptr != cell.data() + cell.size() ||
        !std::isfinite(v)) {
      out.append(cell);
      continue;
    }
    const auto r =
        std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, significant_digits);
    double back = 0;
    std::from_chars(buf, r.ptr, back);
    if (back == v) {
      out.append(cell);  // already that short: kept as written
    } else {
      out.append(buf, r.ptr);
    }
  }
  return out;
}

void write_scenario_results(const ScenarioResult& s, const fs::path& dir) {
  const fs::path folder = dir / s.id;
  io::ensure_directory(folder);
  if (s.id == "fig2to4") {
    io::write_file_atomic(folder / "shape_functions.csv", s.basis_shape_csv);
    io::write_file_atomic(folder / "approximation.csv", s.basis_approx_csv);
    io::write_file_atomic(folder / "kernels.csv", s.basis_kernel_csv);
    io::write_file_atomic(folder / "regressors.csv", s.basis_regressor_csv);
    if (!s.runs.empty()) {
      ojson j;
      j["scenario"] = s.id;
      j["schema_version"] = io::kSchemaVersion;
      j["config"] = ojson::parse(scenario::to_json(s.runs.front().output.scenario));
      j["files"] = {"shape_functions.csv", "approximation.csv", "kernels.csv", "regressors.csv"};
      io::write_file_atomic(folder / "summary.json", j.dump(2) + "\n");
    }
    return;
  }
  // A reused run's traces stay in the folder of the run it copies (named relative to DIR/<id>/).
  const auto traces = [&](const RunResult& r, ojson& summary, const fs::path& rd) {
    if (r.reused_from.empty()) {
      io::ensure_directory(rd);
      io::write_file_atomic(rd / "timeseries.csv", round_csv_numbers(io::timeseries_csv(r.output),
                                                                     kTraceSignificantDigits));
      io::write_file_atomic(rd / "psd.csv",
                            round_csv_numbers(io::psd_csv(r.output), kTraceSignificantDigits));
      // The .mat MATLAB users load (the traces at full precision, the summary inside), as
      // `smlc run` writes it: <scenario name>.mat in the run's folder.
      io::write_mat_file(r.output, io::path_in(rd, r.output.scenario.name, ".mat"));
      return;
    }
    summary["timeseries_csv"] = "../" + r.reused_from + "/timeseries.csv";
    summary["psd_csv"] = "../" + r.reused_from + "/psd.csv";
    summary["note"] =
        "the same run as " + r.reused_from +
        " (configurations equal apart from the name, and from the seed when nothing is random)";
  };
  if (!s.has_runs) {
    const RunResult& r = s.runs.front();
    if (r.reused_from.empty()) {
      io::write_file_atomic(folder / "summary.json", io::summary_json(r.output));
      ojson unused;
      traces(r, unused, folder);
    } else {
      ojson j = ojson::parse(io::summary_json(r.output));
      traces(r, j, folder);
      io::write_file_atomic(folder / "summary.json", j.dump(2) + "\n");
    }
    return;
  }
  // A scenario with runs: summary.json lists them (each with its overrides, its resolved
  // config and its controllers); each run's traces go to its own folder.
  ojson top;
  ojson runs = ojson::array();
  for (const RunResult& r : s.runs) {
    ojson one = ojson::parse(io::summary_json(r.output));
    if (top.empty()) {
      top["scenario"] = s.id;
      for (const char* k : {"smlc_version", "schema_version", "seed"}) {
        if (one.contains(k)) top[k] = one[k];
      }
    }
    ojson entry;
    entry["name"] = r.name;
    entry["overrides"] = r.overrides;
    if (r.refused_without_allow) {
      entry["validation_without_allow_undersampled_basis"] = *r.refused_without_allow;
    }
    for (auto it = one.begin(); it != one.end(); ++it) {
      if (it.key() != "scenario" && it.key() != "smlc_version" && it.key() != "schema_version") {
        entry[it.key()] = it.value();
      }
    }
    traces(r, entry, folder / r.name);
    runs.push_back(entry);
  }
  top["runs"] = runs;
  io::write_file_atomic(folder / "summary.json", top.dump(2) + "\n");
}

}  // namespace smlc::reproduce
