#include "smlc/scenario/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "smlc/disturbance/random.hpp"
#include "smlc/io/files.hpp"
#include "smlc/io/results.hpp"
#include "smlc/scenario/keys.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::scenario {

std::vector<double> SweepAxis::values() const {
  std::vector<double> v;
  for (int i = 0; i < count; ++i) {
    const double f = count == 1 ? 0.0 : static_cast<double>(i) / (count - 1);
    v.push_back(log ? start * std::pow(stop / start, f) : start + (stop - start) * f);
  }
  if (count > 1) v.back() = stop;  // exact end point
  const KeySpec* spec = find_key(key);
  if (spec && spec->type == KeyType::kInt) {
    for (double& x : v) x = std::round(x);  // an integer key takes whole values
  }
  return v;
}

SweepAxis parse_axis(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("--vary \"" + text + "\": " + why +
                                 " (expected key=start:stop:count[:log], for example "
                                 "controllers.smlc.N=10:40:4)");
  };
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw bad("missing key=");
  SweepAxis a;
  a.text = text;
  a.key = text.substr(0, eq);
  std::vector<std::string> parts;
  std::size_t start = eq + 1;
  while (true) {
    const auto c = text.find(':', start);
    parts.push_back(text.substr(start, c == std::string::npos ? c : c - start));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  if (parts.size() < 3 || parts.size() > 4) throw bad("needs 3 or 4 fields after =");
  try {
    std::size_t used = 0;
    a.start = std::stod(parts[0], &used);
    if (used != parts[0].size()) throw bad("start is not a number");
    a.stop = std::stod(parts[1], &used);
    if (used != parts[1].size()) throw bad("stop is not a number");
    a.count = std::stoi(parts[2], &used);
    if (used != parts[2].size()) throw bad("count is not an integer");
  } catch (const std::logic_error&) {
    throw bad("start, stop must be numbers and count an integer");
  }
  if (parts.size() == 4) {
    if (parts[3] != "log") throw bad("the 4th field must be \"log\"");
    a.log = true;
  }
  if (a.count < 1) throw bad("count must be >= 1");
  if (!std::isfinite(a.start) || !std::isfinite(a.stop)) throw bad("start and stop must be finite");
  if (a.log && !(a.start > 0 && a.stop > 0)) throw bad("a log axis needs start, stop > 0");
  const KeySpec* spec = find_key(a.key);
  if (!spec) {
    const std::string hint = suggest_key(a.key);
    throw bad("unknown key" + (hint.empty() ? "" : " (did you mean " + hint + "?)"));
  }
  if (spec->type != KeyType::kFloat && spec->type != KeyType::kInt) {
    throw bad("the key must be numeric, it is " + std::string(to_string(spec->type)));
  }
  return a;
}

namespace {

const std::vector<std::string> kMetricColumns = {
    "steady_rms_um",   "peak_to_peak_um", "f0_amplitude_um", "periods_to_10pct",
    "periods_to_1pct", "u_rms_a",         "status",          "convergence_factor"};

std::string axis_text(const SweepAxis& a) {
  if (!a.text.empty()) return a.text;
  return a.key + "=" + io::shortest(a.start) + ":" + io::shortest(a.stop) + ":" +
         std::to_string(a.count) + (a.log ? ":log" : "");
}

}  // namespace

void check_axes(const std::vector<SweepAxis>& axes, const std::vector<std::string>& sets) {
  if (axes.empty()) throw std::invalid_argument("--vary: at least one axis is needed");
  std::set<std::string> keys;
  for (const SweepAxis& a : axes) {
    if (!keys.insert(a.key).second) {
      throw std::invalid_argument(
          "--vary \"" + axis_text(a) + "\": the key " + a.key +
          " is already on another axis; each key takes one axis (a second one would override "
          "the first, and the table would show values that were never run)");
    }
    for (const std::string& kv : sets) {
      std::string k = kv.substr(0, kv.find('='));
      k.erase(k.find_last_not_of(" \t") + 1);
      if (k == a.key) {
        throw std::invalid_argument("--vary " + a.key + " and --set " + kv +
                                    ": the key is both varied and fixed (the axis would override "
                                    "--set in every run); give it one or the other");
      }
    }
  }
  // The grid's size, before anything is allocated for it (overflow-safe).
  double points = 1;
  std::string counts;
  for (const SweepAxis& a : axes) {
    points *= static_cast<double>(a.count);
    counts += (counts.empty() ? "" : " x ") + std::to_string(a.count);
  }
  if (points > static_cast<double>(kMaxSweepPoints)) {
    char total[64];
    std::snprintf(total, sizeof total, "%.0f", points);
    throw std::invalid_argument(
        "the grid has " + (axes.size() > 1 ? counts + " = " : std::string()) + total +
        " points; a sweep takes at most " + std::to_string(kMaxSweepPoints) +
        " (every point is validated and its configuration held in memory before the first run): "
        "use fewer points per axis, or split the grid into several sweeps (for example one per "
        "value of an axis, that value given with --set)");
  }
  // Every point of an axis is distinct (an integer key rounds its values: N=10:11:3 would run
  // 10, 11, 11 and show one run twice).
  for (const SweepAxis& a : axes) {
    const std::vector<double> v = a.values();
    if (std::set<double>(v.begin(), v.end()).size() != v.size()) {
      std::string list;
      for (std::size_t j = 0; j < v.size() && j < 12; ++j) {
        list += (j ? ", " : "") + io::shortest(v[j]);
      }
      if (v.size() > 12) list += ", ...";
      const KeySpec* spec = find_key(a.key);
      const bool integer = spec && spec->type == KeyType::kInt;
      std::string why = "its " + std::to_string(a.count) + " points repeat a value (" + list + ")";
      if (integer && !a.log) {
        const double lo = std::round(std::min(a.start, a.stop));
        const double hi = std::round(std::max(a.start, a.stop));
        why += ": an integer key takes whole values, and at most " + io::shortest(hi - lo + 1) +
               " distinct ones lie between " + io::shortest(a.start) + " and " +
               io::shortest(a.stop) + "; use a count <= " + io::shortest(hi - lo + 1);
      } else if (integer) {
        why += ": an integer key takes whole values; use a smaller count or a wider range";
      } else {
        why += "; use distinct start and stop, or count 1";
      }
      throw std::invalid_argument("--vary \"" + axis_text(a) + "\": " + why);
    }
  }
}

std::vector<std::string> metric_columns(const Scenario& s, bool numeric_only) {
  std::vector<std::string> out;
  for (const ControllerConfig& c : s.controllers) {
    for (const std::string& m : kMetricColumns) {
      if (numeric_only && m == "status") continue;
      out.push_back(c.name + "." + m);
    }
  }
  return out;
}

namespace {

std::string value_literal(const SweepAxis& a, double v) {
  if (find_key(a.key)->type == KeyType::kInt) return std::to_string(std::llround(v));
  std::string s = io::shortest(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

SweepResult run_sweep(const std::string& file, const std::vector<std::string>& sets,
                      const std::vector<SweepAxis>& axes, int jobs, const std::atomic<bool>* stop,
                      const std::function<void(std::int64_t, std::int64_t)>& progress,
                      std::shared_ptr<const std::string> text) {
  check_axes(axes, sets);
  if (jobs < 0) {
    throw std::invalid_argument("jobs = " + std::to_string(jobs) +
                                ": must be >= 1 threads (0 = all cores)");
  }
  SweepResult r;
  std::vector<std::vector<double>> grid{{}};
  for (const SweepAxis& a : axes) {
    std::vector<std::vector<double>> next;
    for (const auto& g : grid) {
      for (double v : a.values()) {
        auto x = g;
        x.push_back(v);
        next.push_back(x);
      }
    }
    grid = next;
  }
  r.total = static_cast<std::int64_t>(grid.size());
  // Load every point first (cheap): an invalid point stops the sweep before any run.
  LoadOptions base;
  base.overrides = sets;
  // The file is read once (a FIFO has one reading); every grid point loads from its text.
  base.text =
      text ? std::move(text) : std::make_shared<const std::string>(io::read_text_file(file));
  const LoadResult first = load_scenario(file, base);
  if (!first.ok()) throw std::invalid_argument(first.problems_text());
  const std::vector<std::string> names = [&] {
    std::vector<std::string> n;
    for (const auto& c : first.scenario->controllers) n.push_back(c.name);
    return n;
  }();
  r.header = {"index", "seed"};
  for (const auto& a : axes) r.header.push_back(a.key);
  for (const auto& n : names) {
    for (const auto& m : kMetricColumns) r.header.push_back(n + "." + m);
  }
  std::vector<Scenario> points;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    LoadOptions o = base;
    for (std::size_t j = 0; j < axes.size(); ++j) {
      o.overrides.push_back(axes[j].key + "=" + value_literal(axes[j], grid[i][j]));
    }
    const LoadResult lr = load_scenario(file, o);
    if (!lr.ok()) {
      throw std::invalid_argument("grid point " + std::to_string(i) + ":\n" + lr.problems_text());
    }
    Scenario s = *lr.scenario;
    s.seed = derive_seed(first.scenario->seed, i);
    points.push_back(std::move(s));
  }
  std::vector<SweepRow> rows(grid.size());
  std::vector<char> done(grid.size(), 0);
  std::atomic<std::int64_t> next{0};
  std::atomic<std::int64_t> finished{0};
  std::mutex progress_mutex;
  const auto t0 = std::chrono::steady_clock::now();
  const auto worker = [&] {
    while (true) {
      if (stop && stop->load()) return;
      const std::int64_t i = next.fetch_add(1);
      if (i >= r.total) return;
      const Scenario& s = points[static_cast<std::size_t>(i)];
      SweepRow row;
      row.index = i;
      row.values = grid[static_cast<std::size_t>(i)];
      row.seed = s.seed;
      RunOptions ro;
      ro.psd = false;
      Scenario quiet = s;
      quiet.record.signals.clear();  // the table needs the metrics only
      const RunOutput out = run_scenario(quiet, ro);
      for (const auto& c : out.controllers) {
        const auto& m = c.metrics;
        const auto cell = [](const std::optional<double>& v) {
          return v && std::isfinite(*v) ? io::shortest(*v) : std::string();
        };
        const auto icell = [](const std::optional<int>& v) {
          return v ? std::to_string(*v) : std::string();
        };
        std::optional<double> f0;
        if (auto it = m.harmonics_um.find(s.disturbance.f0_hz); it != m.harmonics_um.end()) {
          f0 = it->second;
        }
        std::optional<double> factor;
        if (c.convergence) factor = c.convergence->exact.factor_per_period;
        row.cells.insert(row.cells.end(), {cell(m.steady_rms_um), cell(m.peak_to_peak_um), cell(f0),
                                           icell(m.periods_to_10pct), icell(m.periods_to_1pct),
                                           cell(m.u_rms_a), to_string(c.status), cell(factor)});
      }
      rows[static_cast<std::size_t>(i)] = std::move(row);
      done[static_cast<std::size_t>(i)] = 1;
      const std::int64_t f = ++finished;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(f, r.total);
      }
    }
  };
  if (jobs == 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = static_cast<int>(std::min<std::int64_t>(jobs, std::max<std::int64_t>(r.total, 1)));
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (done[i]) r.rows.push_back(std::move(rows[i]));
  }
  r.partial = static_cast<std::int64_t>(r.rows.size()) < r.total;
  return r;
}

std::string sweep_csv(const SweepResult& r) {
  std::string out;
  for (std::size_t i = 0; i < r.header.size(); ++i) out += (i ? "," : "") + r.header[i];
  out += "\n";
  for (const SweepRow& row : r.rows) {
    out += std::to_string(row.index);
    out += ",";
    out += std::to_string(row.seed);
    for (double v : row.values) {
      out += ",";
      out += io::shortest(v);
    }
    for (const auto& c : row.cells) {
      out += ",";
      out += c;
    }
    out += "\n";
  }
  if (r.partial) {
    out += "# partial: " + std::to_string(r.rows.size()) + " of " + std::to_string(r.total) +
           " runs finished (interrupted)\n";
  }
  return out;
}

}  // namespace smlc::scenario
