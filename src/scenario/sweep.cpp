#include "smlc/scenario/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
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
                                 "controllers.smlc.N=10:40:4, or key=start:stop for every whole "
                                 "value of an integer key, for example seed=1:64)");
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
  if (parts.size() < 2 || parts.size() > 4) throw bad("needs 2, 3 or 4 fields after =");
  const KeySpec* key_spec = find_key(a.key);
  const bool whole = parts.size() == 2;  // key=start:stop: every whole value (integer keys)
  if (whole && key_spec && key_spec->type != KeyType::kInt) {
    throw bad("key=start:stop (every whole value) takes an integer key such as seed");
  }
  try {
    std::size_t used = 0;
    a.start = std::stod(parts[0], &used);
    if (used != parts[0].size()) throw bad("start is not a number");
    a.stop = std::stod(parts[1], &used);
    if (used != parts[1].size()) throw bad("stop is not a number");
    if (!whole) {
      a.count = std::stoi(parts[2], &used);
      if (used != parts[2].size()) throw bad("count is not an integer");
    }
  } catch (const std::logic_error&) {
    throw bad("start, stop must be numbers and count an integer");
  }
  if (whole) {
    if (a.start != std::floor(a.start) || a.stop != std::floor(a.stop)) {
      throw bad("key=start:stop needs whole start and stop");
    }
    const double span = std::abs(a.stop - a.start) + 1;
    if (span > kMaxSweepPoints) {
      throw bad("key=start:stop spans " + io::shortest(span) + " values; a sweep takes at most " +
                std::to_string(kMaxSweepPoints));
    }
    a.count = static_cast<int>(span);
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

bool is_seed_axis(const SweepAxis& a) { return a.key == "seed"; }

std::string value_literal(const SweepAxis& a, double v) {
  if (find_key(a.key)->type == KeyType::kInt) return std::to_string(std::llround(v));
  std::string s = io::shortest(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

std::vector<std::string> sweep_header(const std::vector<SweepAxis>& axes,
                                      const std::vector<std::string>& metrics) {
  std::vector<std::string> h = {"index", "seed"};
  for (const auto& a : axes) {
    if (!is_seed_axis(a)) h.push_back(a.key);
  }
  h.insert(h.end(), metrics.begin(), metrics.end());
  return h;
}

SweepResult run_sweep(const std::string& file, const std::vector<std::string>& sets,
                      const std::vector<SweepAxis>& axes, int jobs, const std::atomic<bool>* stop,
                      const std::function<void(std::int64_t, std::int64_t)>& progress,
                      std::shared_ptr<const std::string> text, bool batched, int rank, int ranks) {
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
  if (ranks < 1 || rank < 0 || rank >= ranks) {
    throw std::invalid_argument("rank " + std::to_string(rank) + " of " + std::to_string(ranks) +
                                ": must be 0 <= rank < ranks");
  }
  // This rank's static block of the grid (all of it for one rank).
  r.first = r.total * rank / ranks;
  r.last = r.total * (rank + 1) / ranks;
  // Load every point first (cheap): an invalid point stops the sweep before any run.
  LoadOptions base;
  base.overrides = sets;
  // The file is read once (a FIFO has one reading); every grid point loads from its text.
  base.text =
      text ? std::move(text) : std::make_shared<const std::string>(io::read_text_file(file));
  const LoadResult first = load_scenario(file, base);
  if (!first.ok()) throw std::invalid_argument(first.problems_text());
  r.header = sweep_header(axes, metric_columns(*first.scenario, false));
  const bool seed_axis = std::any_of(axes.begin(), axes.end(), is_seed_axis);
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
    s.record.signals.clear();  // the table needs the metrics only
    // A seed axis gives each run its seed (Monte Carlo: run i is `smlc run --set seed=v`);
    // else run i draws from derive_seed(seed, i).
    if (!seed_axis) s.seed = derive_seed(first.scenario->seed, i);
    points.push_back(std::move(s));
  }
  std::atomic<std::int64_t> finished{0};
  const auto t0 = std::chrono::steady_clock::now();
  if (jobs == 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs =
      static_cast<int>(std::min<std::int64_t>(jobs, std::max<std::int64_t>(r.last - r.first, 1)));
  ManyOptions mo;
  mo.threads = jobs;
  mo.batched = batched;
  mo.stop = stop;
  mo.on_done = [&](std::size_t) {
    const std::int64_t f = ++finished;
    if (progress) progress(f, r.last - r.first);
  };
  const std::vector<Scenario> block(points.begin() + r.first, points.begin() + r.last);
  const ManyOutput many = run_scenarios(block, mo);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.lane_groups = many.lane_groups;
  for (std::size_t b = 0; b < block.size(); ++b) {
    if (!many.outcomes[b]) continue;
    const std::size_t i = static_cast<std::size_t>(r.first) + b;
    const Scenario& s = points[i];
    SweepRow row;
    row.index = static_cast<std::int64_t>(i);
    for (std::size_t j = 0; j < axes.size(); ++j) {
      if (!is_seed_axis(axes[j])) row.values.push_back(grid[i][j]);  // the seed column has it
    }
    row.seed = s.seed;
    for (const ControllerOutcome& c : *many.outcomes[b]) {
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
      if (c.peer_factor) factor = c.peer_factor;
      row.cells.insert(row.cells.end(), {cell(m.steady_rms_um), cell(m.peak_to_peak_um), cell(f0),
                                         icell(m.periods_to_10pct), icell(m.periods_to_1pct),
                                         cell(m.u_rms_a), to_string(c.status), cell(factor)});
    }
    r.rows.push_back(std::move(row));
    if (many.single_reason[b].empty()) {
      ++r.batched;
    } else {
      ++r.single;
      if (r.single_reason.empty()) r.single_reason = many.single_reason[b];
    }
  }
  r.partial = static_cast<std::int64_t>(r.rows.size()) < r.last - r.first;
  return r;
}

std::string sweep_header_csv(const SweepResult& r) {
  std::string out;
  for (std::size_t i = 0; i < r.header.size(); ++i) out += (i ? "," : "") + r.header[i];
  return out + "\n";
}

std::string sweep_rows_csv(const SweepResult& r) {
  std::string out;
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
  return out;
}

std::string sweep_partial_line(std::int64_t finished, std::int64_t total, const std::string& why) {
  return "# partial: " + std::to_string(finished) + " of " + std::to_string(total) +
         " runs finished (" + why + ")\n";
}

std::string sweep_csv(const SweepResult& r) {
  std::string out = sweep_header_csv(r) + sweep_rows_csv(r);
  if (r.partial) {
    out += sweep_partial_line(static_cast<std::int64_t>(r.rows.size()), r.last - r.first,
                              "interrupted");
  }
  return out;
}

}  // namespace smlc::scenario
