// smlc benchmark ieej: every case for every controller in parallel, the table, summary.json,
// report.md and the plots.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "smlc/batch/batch.hpp"
#include "smlc/benchmark/ieej.hpp"
#include "smlc/io/files.hpp"

namespace smlc::ieej {

namespace {

using ojson = nlohmann::ordered_json;

ojson num(double v) { return std::isfinite(v) ? ojson(v) : ojson(nullptr); }

std::string fmt(double v, int prec = 2) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

// The metrics of a row by name, in summary.json's order.
struct Field {
  const char* key;
  bool higher_is_worse;
  double (*get)(const BenchmarkRow&);
};
const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      {"nrpe_3sigma_pct_tp", true, [](const BenchmarkRow& r) { return r.metrics.nrpe_3sigma_pct; }},
      {"rpe_pp_pct_tp", true, [](const BenchmarkRow& r) { return r.metrics.rpe_pp_pct; }},
      {"pes_3sigma_pct_tp", true, [](const BenchmarkRow& r) { return r.metrics.pes_3sigma_pct; }},
      {"predicted_factor", true,
       [](const BenchmarkRow& r) {
         return r.predicted_factor < 0 ? std::numeric_limits<double>::quiet_NaN()
                                       : r.predicted_factor;
       }},
      {"crossover_hz", false, [](const BenchmarkRow& r) { return r.loop.crossover_hz; }},
      {"phase_margin_deg", false, [](const BenchmarkRow& r) { return r.loop.phase_margin_deg; }},
      {"gain_margin_db", false, [](const BenchmarkRow& r) { return r.loop.gain_margin_db; }},
      {"max_sensitivity_db", true, [](const BenchmarkRow& r) { return r.loop.max_sensitivity_db; }},
  };
  return f;
}

struct Stat {
  double mean = 0, worst = 0;
  int n = 0;
};
Stat stat_of(const BenchmarkResult& r, const std::string& controller, const Field& f) {
  Stat s;
  bool first = true;
  double sum = 0;
  for (const BenchmarkRow& row : r.rows) {
    if (row.metrics.controller != controller) continue;
    const double v = f.get(row);
    if (!std::isfinite(v)) continue;
    sum += v;
    ++s.n;
    if (first || (f.higher_is_worse ? v > s.worst : v < s.worst)) s.worst = v;
    first = false;
  }
  s.mean = s.n ? sum / s.n : std::numeric_limits<double>::quiet_NaN();
  if (!s.n) s.worst = s.mean;
  return s;
}

}  // namespace

std::vector<int> parse_cases(const std::string& text) {
  std::vector<int> out;
  std::stringstream ss(text);
  std::string item;
  const auto bad = [&](const std::string& why) {
    throw std::invalid_argument("--cases \"" + text + "\": " + why +
                                " (write e.g. 1-30, 1,5,15 or 1-5,15; cases are 1..30)");
  };
  const auto to_int = [&](const std::string& s) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != s.size()) bad("\"" + s + "\" is not an integer");
    if (v < 1 || v > kCases) bad("case " + s + " is outside 1..30");
    return v;
  };
  while (std::getline(ss, item, ',')) {
    if (item.empty()) bad("empty item");
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(to_int(item));
    } else {
      const int a = to_int(item.substr(0, dash)), b = to_int(item.substr(dash + 1));
      if (b < a) bad("range " + item + " is decreasing");
      for (int c = a; c <= b; ++c) out.push_back(c);
    }
  }
  if (out.empty()) bad("no case");
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void validate(const BenchmarkOptions& o) {
  std::vector<std::string> p;
  for (const std::string& c : o.controllers) {
    if (c != "baseline" && c != "smlc") {
      p.push_back("--controllers \"" + c + "\": unknown controller (known: baseline, smlc)");
    }
  }
  if (o.controllers.empty()) p.push_back("--controllers: at least one of baseline, smlc");
  for (int c : o.cases) {
    if (c < 1 || c > kCases) p.push_back("--cases " + std::to_string(c) + ": must be 1..30");
  }
  if (o.revolutions < 2 || o.revolutions > 100000) {
    p.push_back("--revolutions " + std::to_string(o.revolutions) +
                ": must be 2..100000 (the benchmark's protocol: 1000)");
  }
  if (o.jobs < 0 || o.jobs > 256) {
    p.push_back("--jobs " + std::to_string(o.jobs) + ": must be 0 (all cores) .. 256");
  }
  // The lanes' loop version: the option, else the environment's (the batched engine's rule).
  if (const std::string isa = batch::batch_isa_problem(o.isa); !isa.empty()) p.push_back(isa);
  if (!p.empty()) {
    std::string msg;
    for (const auto& s : p) msg += (msg.empty() ? "" : "\n  ") + s;
    throw std::invalid_argument(msg);
  }
}

BenchmarkResult run_benchmark(const BenchmarkOptions& opt,
                              const std::function<void(int, int)>& progress) {
  validate(opt);
  BenchmarkResult r;
  r.options = opt;
  if (r.options.cases.empty()) {
    for (int c = 1; c <= kCases; ++c) r.options.cases.push_back(c);
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (opt.rro_table_file.empty()) {
    r.table = generate_rro_table(opt.seed);
    r.table_source = "generated";
  } else {
    r.table = load_rro_table(opt.rro_table_file);
    r.table_source = opt.rro_table_file;
  }
  const std::vector<int>& cases = r.options.cases;
  const std::size_t nc = cases.size(), nk = opt.controllers.size();
  r.rows.resize(nc * nk);
  r.bounds.resize(nc);
  r.sensitivity_hz.clear();
  const Vector fs = logspace_hz(10.0, 0.999 / (2 * kSampleTimeS), 400);
  r.sensitivity_hz.assign(fs.data(), fs.data() + fs.size());
  r.sensitivity_db.resize(nc);
  std::vector<LoopSummary> loops(nc);
  // Tasks: one analysis per case (margins, |S|, bound), then per controller the cases' runs in
  // lane groups of simulate_lanes() cases (the plug-in's factor of each case with them).
  const auto lanes = static_cast<std::size_t>(simulate_lanes(opt.isa));
  r.lanes = static_cast<int>(lanes);
  r.isa = opt.isa.empty() ? batch::batch_isa() : opt.isa;
  const std::size_t groups = (nc + lanes - 1) / lanes;
  const std::size_t total = nc + groups * nk;
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::mutex mu;
  std::exception_ptr error;
  RunOptions ro;
  ro.revolutions = opt.revolutions;
  ro.seed = opt.seed;
  const auto work = [&] {
    for (;;) {
      const std::size_t t = next.fetch_add(1);
      if (t >= total) return;
      try {
        if (t < nc) {
          const IeejModel m = ieej_case(cases[t]);
          loops[t] = baseline_summary(m);
          const ComplexVector s = baseline_sensitivity(m, fs);
          for (Eigen::Index i = 0; i < s.size(); ++i) {
            r.sensitivity_db[t].push_back(20.0 * std::log10(std::abs(s(i))));
          }
          r.bounds[t] = cancellation_bound(m, repeatable_runout(r.table, opt.seed, cases[t]));
        } else {
          const std::size_t i = t - nc;
          const std::size_t k = i / groups;  // controller
          const std::size_t first = i % groups * lanes;
          const std::string& name = opt.controllers[k];
          const bool learn = name == "smlc";
          std::vector<IeejModel> models;
          for (std::size_t c = first; c < std::min(nc, first + lanes); ++c) {
            models.push_back(ieej_case(cases[c]));
          }
          const std::vector<CaseMetrics> got =
              simulate_cases(models, r.table, learn ? &opt.plugin : nullptr, ro, opt.isa);
          for (std::size_t j = 0; j < models.size(); ++j) {
            BenchmarkRow& row = r.rows[(first + j) * nk + k];  // case-major
            row.metrics = got[j];
            row.metrics.controller = name;
            if (learn) row.predicted_factor = plugin_floquet_factor(models[j], opt.plugin);
          }
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(mu);
        if (!error) error = std::current_exception();
      }
      const int d = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(mu);
        progress(d, static_cast<int>(total));
      }
    }
  };
  int jobs = opt.jobs > 0 ? opt.jobs : static_cast<int>(std::thread::hardware_concurrency());
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(total)));
  std::vector<std::thread> pool;
  for (int j = 1; j < jobs; ++j) pool.emplace_back(work);
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  for (std::size_t i = 0; i < r.rows.size(); ++i) r.rows[i].loop = loops[i / nk];
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string format_table(const BenchmarkResult& r) {
  std::ostringstream s;
  s << "IEEJ HDD benchmark V1: " << r.options.cases.size()
    << " cases, R = " << r.options.revolutions << " revolutions, RRO table " << r.table_source
    << ", seed " << r.options.seed << " (metrics in %TP)\n";
  char line[256];
  std::snprintf(line, sizeof line, "%4s %-9s %6s %8s %8s %8s %8s %8s %7s %7s %7s\n", "case", "ctrl",
                "stable", "NRPE3s", "RPEpp", "PES3s", "factor", "fc_Hz", "PM_deg", "GM_dB",
                "maxS_dB");
  s << line;
  for (const BenchmarkRow& row : r.rows) {
    const CaseMetrics& m = row.metrics;
    std::snprintf(
        line, sizeof line, "%4d %-9s %6s %8s %8s %8s %8s %8s %7s %7s %7s\n", m.case_number,
        m.controller.c_str(), m.stable ? "yes" : "NO", fmt(m.nrpe_3sigma_pct).c_str(),
        fmt(m.rpe_pp_pct).c_str(), fmt(m.pes_3sigma_pct).c_str(),
        row.predicted_factor < 0 ? "-" : fmt(row.predicted_factor, 4).c_str(),
        fmt(row.loop.crossover_hz, 0).c_str(), fmt(row.loop.phase_margin_deg, 1).c_str(),
        fmt(row.loop.gain_margin_db, 2).c_str(), fmt(row.loop.max_sensitivity_db, 1).c_str());
    s << line;
  }
  for (const std::string& c : r.options.controllers) {
    for (int w = 0; w < 2; ++w) {
      std::vector<std::string> v;
      for (const Field& f : fields()) {
        const Stat st = stat_of(r, c, f);
        v.push_back(fmt(w == 0 ? st.mean : st.worst, std::string(f.key) == "predicted_factor" ? 4
                                                     : std::string(f.key) == "crossover_hz"   ? 0
                                                                                              : 2));
      }
      int stable = 0, n = 0;
      for (const BenchmarkRow& row : r.rows) {
        if (row.metrics.controller == c) {
          ++n;
          stable += row.metrics.stable;
        }
      }
      std::snprintf(line, sizeof line, "%4s %-9s %6s %8s %8s %8s %8s %8s %7s %7s %7s\n",
                    w == 0 ? "mean" : "worst", c.c_str(),
                    (std::to_string(stable) + "/" + std::to_string(n)).c_str(), v[0].c_str(),
                    v[1].c_str(), v[2].c_str(), v[3] == "-" ? "-" : v[3].c_str(), v[4].c_str(),
                    v[5].c_str(), v[6].c_str(), v[7].c_str());
      s << line;
    }
  }
  return s.str();
}

std::string summary_json(const BenchmarkResult& r) {
  ojson j;
  j["schema_version"] = 1;
  j["benchmark"] = "ieej_v1";
  j["revolutions"] = r.options.revolutions;
  j["rro_table"] = r.table_source;
  j["seed"] = r.options.seed;
  j["cases"] = ojson::array();
  for (const BenchmarkRow& row : r.rows) {
    const CaseMetrics& m = row.metrics;
    ojson c;
    c["case"] = m.case_number;
    c["controller"] = m.controller;
    c["stable"] = m.stable;
    c["nrpe_3sigma_pct_tp"] = num(m.nrpe_3sigma_pct);
    c["rpe_pp_pct_tp"] = num(m.rpe_pp_pct);
    c["pes_3sigma_pct_tp"] = num(m.pes_3sigma_pct);
    c["predicted_factor"] = row.predicted_factor < 0 ? ojson(nullptr) : num(row.predicted_factor);
    c["crossover_hz"] = num(row.loop.crossover_hz);
    c["phase_margin_deg"] = num(row.loop.phase_margin_deg);
    c["gain_margin_db"] = num(row.loop.gain_margin_db);
    c["max_sensitivity_db"] = num(row.loop.max_sensitivity_db);
    c["runout_1x_3x_pct_tp"] = {num(m.harmonic_amp_pct[0]), num(m.harmonic_amp_pct[1]),
                                num(m.harmonic_amp_pct[2])};
    j["cases"].push_back(c);
  }
  for (const std::string& name : r.options.controllers) {
    ojson& s = j["summary"][name];
    for (const Field& f : fields()) {
      const Stat st = stat_of(r, name, f);
      s["mean"][f.key] = num(st.mean);
      s["worst"][f.key] = num(st.worst);
    }
  }
  return j.dump(2) + "\n";
}

void write_outputs(const BenchmarkResult& r, const std::filesystem::path& dir, bool plots) {
  io::ensure_directory(dir);
  io::write_file_atomic(dir / "summary.json", summary_json(r));

  // The RRO table used, one value per sector in tracks: --rro-table and a scenario's
  // runout.table_file (with table_scale = 0.254 um per track) read it back to the same values.
  std::ostringstream rro;
  rro << "# IEEJ benchmark RRO table (" << r.table_source << "), tracks, one value per sector\n";
  rro.precision(17);
  for (const double v : r.table) rro << v << "\n";
  io::write_file_atomic(dir / "rro_table.csv", rro.str());

  // report.md
  std::ostringstream md;
  md << "# IEEJ HDD track-following benchmark V1\n\n"
     << "Cases " << r.options.cases.front() << ".." << r.options.cases.back() << " ("
     << r.options.cases.size() << "), R = " << r.options.revolutions
     << " revolutions, RRO table: " << r.table_source << ", seed " << r.options.seed
     << ". Metrics in % of the track pitch after discarding t < 10 ms (shared/docs/IEEJ.md's "
        "protocol). `factor` is the plug-in's predicted period-to-period factor (< 1: "
        "converges). Margins are the baseline loop's (the plug-in leaves the feedback loop "
        "unchanged). Wall time "
     << fmt(r.wall_s, 2) << " s.\n\n```\n"
     << format_table(r) << "```\n\n";
  md << "## What bounds a learning controller (IEEJ.md's last section, for this table)\n\n"
     << "RPEpp left if every repeatable component below f were cancelled perfectly "
        "(noise-free periodic steady state), as a fraction of the baseline's:\n\n"
     << "| case | baseline RPEpp (%TP, noise-free) | 1.5 kHz | 2 kHz | 2.5 kHz | 3 kHz | 5 kHz "
        "| 8 kHz | learning controllers' RPEpp / baseline's "
        "|\n|---|---|---|---|---|---|---|---|---|\n";
  const std::size_t nk = r.options.controllers.size();
  for (std::size_t c = 0; c < r.options.cases.size(); ++c) {
    const CancellationBound& b = r.bounds[c];
    md << "| " << r.options.cases[c] << " | " << fmt(100 * b.baseline_rpe_pp) << " | "
       << fmt(b.factor_at(1500)) << " | " << fmt(b.factor_at(2000)) << " | "
       << fmt(b.factor_at(2500)) << " | " << fmt(b.factor_at(3000)) << " | "
       << fmt(b.factor_at(5000)) << " | " << fmt(b.factor_at(8000)) << " | ";
    const BenchmarkRow* base = nullptr;
    for (std::size_t k = 0; k < nk; ++k) {
      if (r.rows[c * nk + k].metrics.controller == "baseline") base = &r.rows[c * nk + k];
    }
    for (std::size_t k = 0; k < nk; ++k) {
      const BenchmarkRow& row = r.rows[c * nk + k];
      if (row.metrics.controller == "baseline" || !base) continue;
      md << row.metrics.controller << " " << fmt(row.metrics.rpe_pp_pct / base->metrics.rpe_pp_pct)
         << " ";
    }
    md << "|\n";
  }
  md << "\n![RPE, NRPE spectrum, sensitivity, bound](ieej.png)\n";
  io::write_file_atomic(dir / "report.md", md.str());

  if (!plots) return;
  // The plot's data: the nominal case and the worst case (largest RPEpp of the last
  // controller), every controller's RPE and NRPE spectrum, every case's |S|, the bounds.
  ojson pd;
  std::size_t worst = 0;
  double worst_v = -1;
  for (std::size_t c = 0; c < r.options.cases.size(); ++c) {
    const double v = r.rows[c * nk + nk - 1].metrics.rpe_pp_pct;
    if (std::isfinite(v) && v > worst_v) {
      worst_v = v;
      worst = c;
    }
  }
  const auto pick = [&](std::size_t c) {
    ojson o;
    o["case"] = r.options.cases[c];
    for (std::size_t k = 0; k < nk; ++k) {
      const CaseMetrics& m = r.rows[c * nk + k].metrics;
      o["rpe"][m.controller] = m.rpe_pct;
      o["nrpe_psd"][m.controller] = m.nrpe_psd;
    }
    return o;
  };
  pd["nominal"] = pick(0);
  pd["worst"] = pick(worst);
  pd["sensitivity_hz"] = r.sensitivity_hz;
  pd["sensitivity_db"] = r.sensitivity_db;
  pd["cases"] = r.options.cases;
  pd["bound_hz"] = r.bounds[0].cutoff_hz;
  for (std::size_t c = 0; c < r.options.cases.size(); ++c) {
    pd["bound"].push_back(r.bounds[c].factor);
    ojson ratio;
    const double base = r.rows[c * nk].metrics.rpe_pp_pct;
    for (std::size_t k = 0; k < nk; ++k) {
      const CaseMetrics& m = r.rows[c * nk + k].metrics;
      if (m.controller != "baseline") ratio[m.controller] = num(m.rpe_pp_pct / base);
    }
    pd["ratio"].push_back(ratio);
  }
  io::write_file_atomic(dir / "plot_data.json", pd.dump() + "\n");
  io::run_plot_script("plot_ieej.py", {"--data", (dir / "plot_data.json").string()},
                      dir / "ieej.png");
}

}  // namespace smlc::ieej
