// Many scenarios at once (smlc sweep's grid): the batched engine for those it takes, the single
// simulator for the others, the same outcomes bit for bit either way.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <utility>

#include "smlc/batch/batch.hpp"
#include "smlc/scenario/run.hpp"

namespace smlc::scenario {

std::string batch_refusal(const Scenario& s, const sim::SimulationSpec& spec) {
  for (const ControllerConfig& c : s.controllers) {
    if (c.is_lti()) return "controllers." + c.name + " is an lti chain";
    if (c.is_peer()) {
      return "controllers." + c.name + " is a " +
             (c.peer == "rc" ? "repetitive controller" : "AFC") + " plug-in";
    }
    if (c.is_plugin()) return "controllers." + c.name + " is a learning plug-in";
  }
  if (spec.plant.nonlinear) return "the plant is nonlinear";
  if (!spec.plant.initial_state.empty()) return "the plant has an initial state";
  if (!spec.events.empty()) return "the scenario has [[events]]";
  if (!spec.fast_input.empty()) return "it has an input at the plant rate (noise or flutter)";
  return "";
}

namespace {

// What runs of one batch share (BatchSpec's fields other than the runs).
bool same_batch(const sim::SimulationSpec& a, const sim::SimulationSpec& b) {
  return a.sample_rate_hz == b.sample_rate_hz && a.ticks == b.ticks &&
         a.plant.substeps == b.plant.substeps && a.input_disturbance == b.input_disturbance &&
         a.measurement == b.measurement && a.reference == b.reference && a.sensor == b.sensor &&
         a.actuator == b.actuator && a.metrics_period_s == b.metrics_period_s &&
         a.divergence.bound_um == b.divergence.bound_um &&
         a.divergence.factor == b.divergence.factor;
}

// Runs f(i) for i in 0..n-1 on `threads` workers, stopping early when *stop is set.
template <class F>
void parallel_for(std::size_t n, int threads, const std::atomic<bool>* stop, const F& f) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&] {
    while (!(stop && stop->load())) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        f(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        return;
      }
    }
  };
  const auto count = static_cast<std::size_t>(std::max(1, threads));
  if (count == 1 || n <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (std::size_t t = 0; t < std::min(count, n); ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

struct Lane {
  std::size_t point = 0;
  std::size_t controller = 0;
};

// The outcomes of controller slots not yet run: names, learning flags.
std::vector<ControllerOutcome> blank_outcomes(const Scenario& s) {
  std::vector<ControllerOutcome> out;
  for (const ControllerConfig& c : s.controllers) {
    ControllerOutcome o;
    o.name = c.name;
    o.learning = c.learning;
    out.push_back(o);
  }
  return out;
}

}  // namespace

ManyOutput run_scenarios(const std::vector<Scenario>& scenarios, const ManyOptions& options) {
  const std::size_t n = scenarios.size();
  ManyOutput out;
  out.outcomes.resize(n);
  out.single_reason.resize(n);
  std::vector<sim::SimulationSpec> specs(n);
  for (std::size_t i = 0; i < n; ++i) {
    specs[i] = simulation_spec(scenarios[i]);
    out.single_reason[i] = options.batched ? batch_refusal(scenarios[i], specs[i])
                                           : "the single simulator was asked for";
  }
  const std::atomic<bool>* stop = options.stop;
  const auto stopped = [stop] { return stop && stop->load(); };
  std::mutex done_mutex;
  const auto done = [&](std::size_t i) {
    if (!options.on_done) return;
    const std::lock_guard<std::mutex> lock(done_mutex);
    options.on_done(i);
  };

  // 1. The convergence prediction depends on the configuration, not on the seed: one analysis
  // per distinct scenario without its seed (a seed sweep analyses once).
  std::map<std::string, std::size_t> key_index;
  std::vector<std::size_t> analysis_of(n);
  std::vector<std::size_t> first_point;
  for (std::size_t i = 0; i < n; ++i) {
    Scenario unseeded = scenarios[i];
    unseeded.seed = 0;
    const auto [it, fresh] = key_index.emplace(to_json(unseeded, -1), first_point.size());
    if (fresh) first_point.push_back(i);
    analysis_of[i] = it->second;
  }
  std::vector<std::vector<ControllerOutcome>> analyses(first_point.size());
  parallel_for(first_point.size(), options.threads, stop, [&](std::size_t a) {
    const Scenario& s = scenarios[first_point[a]];
    std::vector<ControllerOutcome> o = blank_outcomes(s);
    std::vector<std::string> warnings;
    predict_convergence(s, o, warnings);
    analyses[a] = std::move(o);
  });
  if (stopped()) return out;
  const auto with_analysis = [&](std::size_t i, std::vector<ControllerOutcome>& o) {
    const std::vector<ControllerOutcome>& a = analyses[analysis_of[i]];
    for (std::size_t c = 0; c < o.size() && c < a.size(); ++c) {
      o[c].convergence = a[c].convergence;
      o[c].convergence_error = a[c].convergence_error;
      o[c].peer_factor = a[c].peer_factor;
      o[c].peer_factor_basis = a[c].peer_factor_basis;
    }
  };

  // 2. The scenarios the batched engine does not take, one at a time on the threads.
  std::vector<std::size_t> single;
  for (std::size_t i = 0; i < n; ++i) {
    if (!out.single_reason[i].empty()) single.push_back(i);
  }
  parallel_for(single.size(), options.threads, stop, [&](std::size_t j) {
    const std::size_t i = single[j];
    RunOptions ro;
    ro.analyze = false;
    ro.psd = false;
    RunOutput r = run_scenario(scenarios[i], ro);
    with_analysis(i, r.controllers);
    out.outcomes[i] = std::move(r.controllers);
    done(i);
  });

  // 3. The others in batches of runs that share everything but plant, gains and seed.
  std::vector<std::vector<std::size_t>> classes;
  for (std::size_t i = 0; i < n; ++i) {
    if (!out.single_reason[i].empty()) continue;
    auto it = std::find_if(classes.begin(), classes.end(),
                           [&](const auto& c) { return same_batch(specs[c.front()], specs[i]); });
    if (it == classes.end()) {
      classes.push_back({i});
    } else {
      it->push_back(i);
    }
  }
  // Each class runs in chunks of points, each chunk's two batches one after the other, so that
  // a chunk's noise tapes and metrics buffers are freed for the next chunk's rather than all
  // of the sweep's held at once (on this kind of machine the first touch of a fresh page costs
  // about as much as drawing the noise it would hold). A chunk fills every thread's lane groups
  // twice over; the results do not depend on how the points are chunked.
  const std::size_t chunk_points =
      std::max<std::size_t>(32, 2 * static_cast<std::size_t>(batch::batch_lanes()) *
                                    static_cast<std::size_t>(std::max(1, options.threads)));
  std::vector<std::vector<std::size_t>> chunks;
  for (const std::vector<std::size_t>& c : classes) {
    for (std::size_t at = 0; at < c.size(); at += chunk_points) {
      chunks.emplace_back(
          c.begin() + static_cast<std::ptrdiff_t>(at),
          c.begin() + static_cast<std::ptrdiff_t>(std::min(c.size(), at + chunk_points)));
    }
  }
  // The chunks' noise tapes, reused from chunk to chunk (cleared, their memory kept).
  std::vector<batch::NoiseTape> tape_pool;
  // Per point, each written by the chunk of the point only.
  std::vector<std::vector<ControllerOutcome>> result(n);
  // Each lane's metrics, made at its first block and finished at its last, so that a lane
  // group's buffers are freed for the next group's rather than all of them held at once (the
  // first touch of fresh pages cost more than the metrics). Finished lanes hold nullopt.
  std::vector<std::vector<std::optional<analysis::MetricsAccumulator>>> acc(n);
  std::vector<std::vector<char>> finished(n);
  std::vector<analysis::RecordGeometry> geometry(n);
  std::vector<std::vector<double>> harmonics(n);
  std::vector<std::optional<sim::SteadyPeak>> peak(n);
  std::vector<std::optional<double>> bound(n);
  for (const std::vector<std::size_t>& cls : chunks) {
    if (stopped()) return out;
    const sim::SimulationSpec& shared = specs[cls.front()];
    for (std::size_t i : cls) {
      const Scenario& s = scenarios[i];
      result[i] = blank_outcomes(s);
      geometry[i] = analysis::record_geometry(s.sample_rate_hz, s.period_s());
      harmonics[i] = s.harmonic_frequencies_hz();
      acc[i].resize(s.controllers.size());
      finished[i].assign(s.controllers.size(), 0);
    }
    const auto accumulator = [&](std::size_t i, std::size_t c) -> analysis::MetricsAccumulator& {
      if (!acc[i][c]) acc[i][c].emplace(geometry[i], specs[i].ticks, harmonics[i], -1);
      return *acc[i][c];
    };
    const auto finish = [&](std::size_t i, std::size_t c) {
      result[i][c].metrics = accumulator(i, c).finish();
      acc[i][c].reset();
      finished[i][c] = 1;
    };
    std::map<std::uint64_t, batch::NoiseTape*> tape_of_seed;  // see below
    // One batch of the given lanes; each lane streams into its accumulators.
    const auto run = [&](const std::vector<Lane>& lanes, bool baselines) {
      if (lanes.empty()) return;
      batch::BatchSpec b;
      b.sample_rate_hz = shared.sample_rate_hz;
      b.ticks = shared.ticks;
      b.substeps = shared.plant.substeps;
      b.input_disturbance = shared.input_disturbance;
      b.measurement = shared.measurement;
      b.reference = shared.reference;
      b.sensor = shared.sensor;
      b.actuator = shared.actuator;
      b.record_e = false;
      b.record_u = false;
      b.bound_um = shared.divergence.bound_um;
      b.threads = options.threads;
      for (const Lane& l : lanes) {
        const sim::SimulationSpec& s = specs[l.point];
        batch::RunSpec r;
        r.plant = s.plant.discrete;
        r.controller = s.controllers[l.controller];
        r.seed = s.seed;
        if (!baselines && shared.divergence.bound_um <= 0) r.bound_um = bound[l.point].value_or(0);
        b.runs.push_back(std::move(r));
        if (!tape_of_seed.empty()) {
          const auto t = tape_of_seed.find(s.seed);
          b.tapes.push_back(t == tape_of_seed.end() ? nullptr : t->second);
        }
      }
      b.on_block = [&](const batch::LaneBlock& v) {
        const Lane& l = lanes[v.run];
        analysis::MetricsAccumulator& a = accumulator(l.point, l.controller);
        a.add(v.e_um, v.u_a);
        if (baselines) peak[l.point]->add(v.first_tick, v.e_um);
        if (a.samples() == specs[l.point].ticks) finish(l.point, l.controller);
      };
      const batch::BatchResult r = batch::run_batch(b);
      out.lane_groups += r.groups;
      for (std::size_t k = 0; k < lanes.size(); ++k) {
        const batch::RunResult& rr = r.runs[k];
        ControllerOutcome& o = result[lanes[k].point][lanes[k].controller];
        o.status = rr.status;
        o.diverged_at_s = rr.diverged_at_s;
        o.diverged_cause =
            rr.status == sim::RunStatus::kDiverged ? to_string(rr.diverged_cause) : "";
        if (baselines) {
          // simulate(): bound = factor x the baseline's steady peak, when finite and positive.
          const double v = specs[lanes[k].point].divergence.factor *
                           peak[lanes[k].point]->finish(rr.ticks_completed);
          if (std::isfinite(v) && v > 0) bound[lanes[k].point] = v;
        }
      }
    };
    // First pass: each scenario's baseline alone, without a bound (as simulate()); second
    // pass: every other controller with the bound its baseline gave.
    std::vector<Lane> first, second;
    for (std::size_t i : cls) {
      const int base = shared.divergence.bound_um > 0 ? -1 : sim::resolve_baseline(specs[i]);
      for (std::size_t c = 0; c < specs[i].controllers.size(); ++c) {
        if (static_cast<int>(c) == base) {
          first.push_back({i, c});
          peak[i] =
              sim::SteadyPeak(shared.sample_rate_hz, sim::metrics_period(shared), shared.ticks);
        } else {
          second.push_back({i, c});
        }
      }
    }
    // A point's baseline and its other controllers draw the same noise from the same seed, in
    // the two batches: the first records each seed's noisy signals (batch::NoiseTape), the
    // second reads them instead of drawing again. Only while the tapes are small next to the
    // memory a user expects of a sweep (kMaxTapeBytes), else every run draws its own.
    if (!first.empty() && !second.empty()) {
      constexpr double kMaxTapeBytes = 256.0 * 1024 * 1024;
      std::size_t noisy = 0;
      for (const SignalSpec* g :
           {&shared.input_disturbance, &shared.measurement, &shared.reference}) {
        noisy += g->draws_noise();
      }
      std::set<std::uint64_t> seeds;
      for (const Lane& l : first) seeds.insert(specs[l.point].seed);
      const double bytes = static_cast<double>(seeds.size()) * static_cast<double>(noisy) *
                           static_cast<double>(shared.ticks) * sizeof(double);
      if (noisy > 0 && bytes <= kMaxTapeBytes) {
        if (tape_pool.size() < seeds.size()) tape_pool.resize(seeds.size());
        std::size_t j = 0;
        for (const std::uint64_t seed : seeds) {
          batch::NoiseTape& t = tape_pool[j++];
          t.seed = seed;
          for (std::vector<double>& v : t.signal) v.clear();
          tape_of_seed[seed] = &t;
        }
      }
    }
    run(first, true);
    if (stopped()) return out;
    run(second, false);
    for (std::size_t i : cls) {
      for (std::size_t c = 0; c < result[i].size(); ++c) {
        if (!finished[i][c]) finish(i, c);  // a run that stopped early (or never started)
      }
      finish_outcomes(result[i]);
      with_analysis(i, result[i]);
      out.outcomes[i] = std::move(result[i]);
      done(i);
    }
  }
  return out;
}

}  // namespace smlc::scenario
