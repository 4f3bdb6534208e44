#include "smlc/sim/simulation.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "smlc/control/validate.hpp"
#include "smlc/kernel/peer_plugin.hpp"
#include "smlc/kernel/phase_clock.hpp"
#include "smlc/lti/modal.hpp"

namespace smlc::sim {
namespace {

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

using Lti = LtiPlant<16>;
using Pid = PidController<double>;
using Smlc = SlidingModeLearningController<double, 1>;
using LtiCtl = LtiController<double>;
using Plugin = LearningPlugin<double>;
using RcPeer = RepetitivePeer;

// Owns a clone of a NonlinearPlant prototype (one virtual call per plant step).
struct NlPlant {
  std::unique_ptr<NonlinearPlant> p;
  [[nodiscard]] double output() const { return p->output(); }
  void step(double u, double dt) { p->step(u, dt); }
  void reset() { p->reset(); }
};

using AnyLoop =
    std::variant<ClosedLoop<Lti, Pid>, ClosedLoop<Lti, Smlc>, ClosedLoop<NlPlant, Pid>,
                 ClosedLoop<NlPlant, Smlc>, ClosedLoop<Lti, LtiCtl>, ClosedLoop<Lti, Plugin>,
                 ClosedLoop<NlPlant, LtiCtl>, ClosedLoop<NlPlant, Plugin>, ClosedLoop<Lti, RcPeer>,
                 ClosedLoop<Lti, AfcPeer>, ClosedLoop<NlPlant, RcPeer>,
                 ClosedLoop<NlPlant, AfcPeer>>;

constexpr std::int64_t kBlock = 1024;
constexpr double kNoBound = std::numeric_limits<double>::max();

// Per-period statistics, accumulated block by block.
struct PeriodStats {
  double fs = 0, period_s = 0;
  std::int64_t j = 0;      // current period (0-based)
  std::int64_t start = 0;  // first tick of period j
  std::int64_t next = 0;   // first tick of period j + 1
  double sum_e2 = 0, sum_u2 = 0, e_min = 0, e_max = 0, e_abs = 0;
  std::int64_t count = 0;

  void begin(double sample_rate_hz, double t) {
    fs = sample_rate_hz;
    period_s = t;
    j = 0;
    start = 0;
    next = period_start_tick(fs, period_s, 1);
    clear();
  }
  void clear() {
    sum_e2 = sum_u2 = 0;
    e_min = std::numeric_limits<double>::infinity();
    e_max = -std::numeric_limits<double>::infinity();
    e_abs = 0;
    count = 0;
  }
  void add(std::int64_t k, double e, double u, ControllerResult& r) {
    if (k == next) {
      const double n = static_cast<double>(count);
      r.period_rms_um.push_back(std::sqrt(sum_e2 / n));
      r.period_peak_to_peak_um.push_back(e_max - e_min);
      r.period_peak_abs_um.push_back(e_abs);
      r.period_u_rms_a.push_back(std::sqrt(sum_u2 / n));
      ++j;
      start = next;
      next = period_start_tick(fs, period_s, j + 1);
      clear();
    }
    sum_e2 += e * e;
    sum_u2 += u * u;
    e_min = std::min(e_min, e);
    e_max = std::max(e_max, e);
    e_abs = std::max(e_abs, std::abs(e));
    ++count;
  }
  // A period that ends exactly at the end of the run is complete.
  void finish(std::int64_t ticks_done, ControllerResult& r) {
    if (ticks_done == next && count > 0) add(next, 0.0, 0.0, r);
  }
};

struct LoopRun {
  int index = 0;  // controller index in the spec
  AnyLoop loop;
  PeriodStats stats;
  bool has_stats = false;
  std::int64_t next_record = 0;
  double sum_u2 = 0, u_peak = 0;
  std::optional<SteadyPeak> peak;  // the baseline's (DivergenceSpec::baseline)
};

double first_periodic_period(const SignalSpec& s) {
  if (!s.sinusoids.empty()) return 1.0 / s.sinusoids.front().f0_hz;
  if (!s.runouts.empty()) return 1.0 / s.runouts.front().f0_hz;
  return 0.0;
}

template <typename Plant>
Plant make_plant(const SimulationSpec& spec) {
  if constexpr (std::is_same_v<Plant, Lti>) {
    const StateSpace& sys = spec.plant.discrete;
    Lti p;
    init_lti_plant(p, sys);
    p.set_state(spec.plant.initial_state);
    return p;
  } else {
    return NlPlant{spec.plant.nonlinear->clone()};
  }
}

// The kernel blocks of a chain (the spec was validated: every init succeeds).
std::vector<LtiCtl::Block> chain_blocks(const ControllerSpec& c) {
  std::vector<LtiCtl::Block> out(c.blocks.size());
  for (std::size_t i = 0; i < c.blocks.size(); ++i) {
    const StateSpace& s = c.blocks[i].discrete;
    (void)out[i].init(s.A(), s.B(), s.C(), s.D(), c.blocks[i].rate_divisor);
  }
  return out;
}

// Why a chain controller's kernel refuses its spec ("" = it accepts it).
std::string chain_problem(const ControllerSpec& c, double dt, int substeps) {
  if (c.blocks.size() > 8) return std::to_string(c.blocks.size()) + " blocks: at most 8";
  for (std::size_t i = 0; i < c.blocks.size(); ++i) {
    const ChainBlockSpec& b = c.blocks[i];
    const std::string pre = "blocks[" + std::to_string(i) + "]";
    const double want = dt / b.rate_divisor;
    if (b.rate_divisor < 1 || substeps % b.rate_divisor != 0) {
      return pre + ".rate_divisor = " + std::to_string(b.rate_divisor) +
             ": must divide plant.substeps = " + std::to_string(substeps);
    }
    if (!(std::abs(b.discrete.dt() - want) <= 1e-9 * want)) {
      return pre + ".discrete.dt = " + num(b.discrete.dt()) +
             ": must be dt / rate_divisor = " + num(want) + " s";
    }
    if (b.discrete.ninputs() != 1 || b.discrete.noutputs() != 1 || b.discrete.nstates() > 16) {
      return pre + ": must be SISO with at most 16 states";
    }
    LtiCtl::Block k;
    if (k.init(b.discrete.A(), b.discrete.B(), b.discrete.C(), b.discrete.D(), b.rate_divisor) !=
        InitStatus::kOk) {
      return pre + ": the kernel block refuses it (non-finite entries)";
    }
  }
  const std::vector<LtiCtl::Block> blocks = chain_blocks(c);
  InitStatus st = InitStatus::kOk;
  if (c.kind == ControllerKind::kLti) {
    LtiCtl probe;
    st = probe.init(blocks, substeps);
  } else if (c.kind == ControllerKind::kRepetitive) {
    RcPeer probe;
    st = probe.init(c.rc, dt, blocks, substeps, c.inject);
  } else if (c.kind == ControllerKind::kAfc) {
    AfcPeer probe;
    st = probe.init(c.afc, dt, blocks, substeps, c.inject);
  } else {
    Plugin probe;
    st = probe.init(c.smlc, dt, blocks, substeps, c.inject, c.learn);
  }
  if (st != InitStatus::kOk) return std::string("the kernel refuses the chain: ") + to_string(st);
  return "";
}

// The z table of the last SMLC this thread set up with a table it built, offered to the next
// SMLC's init() when it serves that configuration (SlidingModeLearningController::table_serves:
// the same sample time and the same table, else init() builds its own): a sweep's runs
// of one configuration on the single simulator build their table once per thread instead of
// once per run (12 % of a 64-seed sweep on --no-batch). The copy has the built table's values,
// so the bits of every result are the same. Tables above kMaxKeptTableEntries (8 MB) are not
// kept, so a long run's memory is not doubled.
constexpr std::int64_t kMaxKeptTableEntries = std::int64_t{1} << 20;

void init_smlc(Smlc& controller, const SmlcConfig& config, double dt) {
  thread_local std::optional<Smlc> kept;
  const bool reuse = kept && kept->table_serves(config, dt);
  (void)controller.init(config, dt, reuse ? &*kept : nullptr);
  if (!reuse && controller.uses_table() &&
      controller.table_entries() <= static_cast<std::size_t>(kMaxKeptTableEntries)) {
    kept = controller;
  }
}

template <typename Plant>
AnyLoop make_loop_with(const SimulationSpec& spec, const ControllerSpec& c, double dt) {
  if (c.kind == ControllerKind::kLti) {
    ClosedLoop<Plant, LtiCtl> l;
    l.plant = make_plant<Plant>(spec);
    (void)l.controller.init(chain_blocks(c), spec.plant.substeps);
    l.configure(spec.sensor, spec.actuator, spec.plant.substeps, dt);
    return l;
  }
  if (c.kind == ControllerKind::kPlugin) {
    ClosedLoop<Plant, Plugin> l;
    l.plant = make_plant<Plant>(spec);
    (void)l.controller.init(c.smlc, dt, chain_blocks(c), spec.plant.substeps, c.inject, c.learn);
    l.configure(spec.sensor, spec.actuator, spec.plant.substeps, dt);
    return l;
  }
  if (c.kind == ControllerKind::kRepetitive) {
    ClosedLoop<Plant, RcPeer> l;
    l.plant = make_plant<Plant>(spec);
    (void)l.controller.init(c.rc, dt, chain_blocks(c), spec.plant.substeps, c.inject);
    l.configure(spec.sensor, spec.actuator, spec.plant.substeps, dt);
    if (c.on_rc_start) c.on_rc_start(l.controller.learner());
    return l;
  }
  if (c.kind == ControllerKind::kAfc) {
    ClosedLoop<Plant, AfcPeer> l;
    l.plant = make_plant<Plant>(spec);
    (void)l.controller.init(c.afc, dt, chain_blocks(c), spec.plant.substeps, c.inject);
    l.configure(spec.sensor, spec.actuator, spec.plant.substeps, dt);
    if (c.on_afc_start) c.on_afc_start(l.controller.learner());
    return l;
  }
  if (c.kind == ControllerKind::kPid) {
    ClosedLoop<Plant, Pid> l;
    l.plant = make_plant<Plant>(spec);
    l.controller.init(c.pid, dt);
    l.configure(spec.sensor, spec.actuator, spec.plant.substeps, dt);
    return l;
  }
  ClosedLoop<Plant, Smlc> l;
  l.plant = make_plant<Plant>(spec);
  init_smlc(l.controller, c.smlc, dt);
  l.configure(spec.sensor, spec.actuator, spec.plant.substeps, dt);
  if (c.on_start) c.on_start(l.controller);
  return l;
}

AnyLoop make_loop(const SimulationSpec& spec, const ControllerSpec& c, double dt) {
  if (spec.plant.nonlinear) return make_loop_with<NlPlant>(spec, c, dt);
  return make_loop_with<Lti>(spec, c, dt);
}

// A fresh generator of a run's signal (slot: which of the run's signals). The last one this
// thread built for each slot is kept, unrun, with its spec and rate: a run of the same signal
// takes a copy with its noise streams seeded for its seed (SignalGenerator::with_seed, the same
// samples as constructing it) instead of tabulating its waveforms again, which was 8 % of a
// 64-seed sweep on --no-batch (the sin calls of the tables).
SignalGenerator fresh_signal(std::size_t slot, const SignalSpec& spec, double fs,
                             std::uint64_t seed, const char* name) {
  struct Kept {
    SignalSpec spec;
    double fs = 0;
    std::optional<SignalGenerator> generator;
  };
  thread_local std::array<Kept, 4> kept;
  Kept& k = kept[slot];
  if (k.generator && k.fs == fs && k.spec == spec) return k.generator->with_seed(seed);
  SignalGenerator g(spec, fs, seed, name);  // throws on a bad spec, before anything is kept
  k.generator = g;
  k.spec = spec;
  k.fs = fs;
  return g;
}

// One pass over the run for the loops given; fills their results.
void run_pass(const SimulationSpec& spec, std::vector<LoopRun>& runs,
              std::vector<ControllerResult>& results) {
  const double fs = spec.sample_rate_hz;
  SignalGenerator gin = fresh_signal(0, spec.input_disturbance, fs, spec.seed, "input_disturbance");
  SignalGenerator gmeas = fresh_signal(1, spec.measurement, fs, spec.seed, "measurement");
  SignalGenerator gref = fresh_signal(2, spec.reference, fs, spec.seed, "reference");
  const int sub = spec.plant.substeps;
  const bool has_fast = !spec.fast_input.empty();
  SignalGenerator gfast;
  if (has_fast) gfast = fresh_signal(3, spec.fast_input, fs * sub, spec.seed, "fast_input");
  std::vector<double> fast(has_fast ? static_cast<std::size_t>(kBlock * sub) : 0);
  std::vector<SimEvent> events = spec.events;
  std::stable_sort(events.begin(), events.end(),
                   [](const SimEvent& a, const SimEvent& b) { return a.tick < b.tick; });
  std::vector<double> d(kBlock), m(kBlock), r(kBlock), be(kBlock), bu(kBlock), bw(kBlock),
      bs(kBlock), by(kBlock), mn(kBlock), bp(kBlock);
  const RecordSpec& rec = spec.record;
  const bool stream = static_cast<bool>(spec.on_block);
  std::size_t next_event = 0;
  std::int64_t dropout_until = 0;
  for (std::int64_t k0 = 0; k0 < spec.ticks;) {
    double outlier = 0.0;
    while (next_event < events.size() && events[next_event].tick <= k0) {
      const SimEvent& ev = events[next_event++];
      switch (ev.action) {
        case EventAction::kSetControllerPeriod:
          for (auto& run : runs) {
            if (ev.index != -1 && ev.index != run.index) continue;
            std::visit(
                [&](auto& l) {
                  if constexpr (requires { l.controller.change_period(ev.value); }) {
                    (void)l.controller.change_period(ev.value);
                  }
                },
                run.loop);
          }
          break;
        case EventAction::kScaleDisturbance:
          gin.scale(ev.index, ev.value);
          break;
        case EventAction::kDisturbancePhaseJump:
          gin.phase_jump(ev.index, ev.value);
          break;
        case EventAction::kSetDisturbanceFrequency:
          gin.set_frequency(ev.index, ev.value);
          break;
        case EventAction::kMeasurementDropout:
          // To the end of the run at most (tick + count would overflow for a huge count).
          dropout_until = std::max(
              dropout_until, ev.count >= spec.ticks - ev.tick ? spec.ticks : ev.tick + ev.count);
          break;
        case EventAction::kMeasurementOutlier:
          outlier += ev.value;
          break;
        case EventAction::kSetActuatorLimit:
          for (auto& run : runs) std::visit([&](auto& l) { l.limit_a = ev.value; }, run.loop);
          break;
      }
    }
    std::int64_t n = std::min(kBlock, spec.ticks - k0);
    if (next_event < events.size()) n = std::min(n, events[next_event].tick - k0);
    const std::span<double> ds(d.data(), static_cast<std::size_t>(n));
    const std::span<double> ms(m.data(), static_cast<std::size_t>(n));
    const std::span<double> rs(r.data(), static_cast<std::size_t>(n));
    gin.fill(ds);
    gmeas.fill(ms);
    gref.fill(rs);
    if (has_fast) gfast.fill(std::span<double>(fast.data(), static_cast<std::size_t>(n * sub)));
    ms[0] += outlier;
    if (stream) std::copy(ms.begin(), ms.end(), mn.begin());  // the PES's sensor-side part
    for (std::int64_t i = 0; i < n && k0 + i < dropout_until; ++i) {
      ms[static_cast<std::size_t>(i)] = std::numeric_limits<double>::quiet_NaN();
    }
    for (auto& run : runs) {
      ControllerResult& res = results[static_cast<std::size_t>(run.index)];
      BlockOutputs out;
      out.e_um = be.data();
      out.u_a = bu.data();
      out.w_a = (rec.w || stream) ? bw.data() : nullptr;
      out.s = (rec.s || stream) ? bs.data() : nullptr;
      out.y_um = (rec.measurement || stream) ? by.data() : nullptr;
      bool was_running = true;
      const std::int64_t done = std::visit(
          [&](auto& l) {
            was_running = l.running;
            const std::int64_t c =
                run_block(l, k0, n, d.data(), m.data(), spec.reference.empty() ? nullptr : r.data(),
                          out, has_fast ? fast.data() : nullptr);
            if (was_running && !l.running) {
              res.status = RunStatus::kDiverged;
              res.diverged_at_s = static_cast<double>(l.diverged_tick) / fs;
              res.diverged_cause = l.cause;
            }
            return c;
          },
          run.loop);
      if (!was_running) continue;
      res.nonfinite_measurements += out.nonfinite_measurements;
      res.saturated_ticks += out.saturated;
      for (std::int64_t i = 0; i < done; ++i) {
        const double e = be[static_cast<std::size_t>(i)];
        const double u = bu[static_cast<std::size_t>(i)];
        run.sum_u2 += u * u;
        run.u_peak = std::max(run.u_peak, std::abs(u));
        if (run.has_stats) run.stats.add(k0 + i, e, u, res);
      }
      if (run.peak)
        run.peak->add(k0, std::span<const double>(be.data(), static_cast<std::size_t>(done)));
      for (; run.next_record < k0 + done; run.next_record += rec.decimation) {
        const auto i = static_cast<std::size_t>(run.next_record - k0);
        if (rec.e) res.trace.e_um.push_back(be[i]);
        if (rec.u) res.trace.u_a.push_back(bu[i]);
        if (rec.w) res.trace.w_a.push_back(bw[i]);
        if (rec.s) res.trace.s.push_back(bs[i]);
        if (rec.measurement) res.trace.y_um.push_back(by[i]);
      }
      res.ticks_completed = k0 + done;
      if (stream && done > 0) {
        const auto sz = static_cast<std::size_t>(done);
        BlockView v;
        v.controller = run.index;
        v.first_tick = k0;
        v.e_um = {be.data(), sz};
        v.u_a = {bu.data(), sz};
        v.w_a = {bw.data(), sz};
        v.s = {bs.data(), sz};
        v.y_um = {by.data(), sz};
        for (std::size_t i = 0; i < sz; ++i) bp[i] = be[i] + mn[i];
        v.pes_um = {bp.data(), sz};
        spec.on_block(v);
      }
    }
    k0 += n;
  }
  for (auto& run : runs) {
    ControllerResult& res = results[static_cast<std::size_t>(run.index)];
    if (run.has_stats) run.stats.finish(res.ticks_completed, res);
    const auto n = static_cast<double>(std::max<std::int64_t>(res.ticks_completed, 1));
    res.u_rms_a = std::sqrt(run.sum_u2 / n);
    res.u_peak_a = run.u_peak;
  }
}

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

}  // namespace

bool init_lti_plant(LtiPlant<16>& plant, const StateSpace& sys, bool prefer_modal) {
  if (!plant.init(sys.A(), sys.B(), sys.C(), sys.D())) return false;
  if (!prefer_modal) return true;
  // The modal form of the last plant this thread set up, kept with its realisation's bits: a
  // sweep's runs of one plant on the single simulator compute it once per thread, not once
  // per loop (the same form, so the same bits).
  struct Kept {
    std::string key;
    LtiPlant<16>::Form form;
    bool ok = false;
  };
  thread_local Kept kept;
  std::string key = realisation_key(sys);
  if (key != kept.key) {
    kept.ok = modal_form(sys, kept.form).ok;
    kept.key = std::move(key);
  }
  if (kept.ok) (void)plant.use_modal(kept.form);
  return true;
}

double metrics_period(const SimulationSpec& spec) {
  return spec.metrics_period_s > 0 ? spec.metrics_period_s
                                   : first_periodic_period(spec.input_disturbance);
}

int resolve_baseline(const SimulationSpec& spec) {
  int baseline = spec.divergence.baseline;
  if (baseline == -1) {
    for (std::size_t i = 0; i < spec.controllers.size(); ++i) {
      if (starts_with(spec.controllers[i].name, "pd")) {
        baseline = static_cast<int>(i);
        break;
      }
    }
    for (std::size_t i = 0; i < spec.controllers.size() && baseline == -1; ++i) {
      if (spec.controllers[i].kind == ControllerKind::kLti) baseline = static_cast<int>(i);
    }
  }
  return baseline;
}

SteadyPeak::SteadyPeak(double sample_rate_hz, double period_s, std::int64_t ticks)
    : fs_(sample_rate_hz), period_s_(period_s), tail_from_(ticks / 2) {
  if (period_s_ > 0) next_ = period_start_tick(fs_, period_s_, 1);
}

void SteadyPeak::add(std::int64_t first_tick, std::span<const double> e_um) noexcept {
  for (std::size_t i = 0; i < e_um.size(); ++i) {
    const std::int64_t k = first_tick + static_cast<std::int64_t>(i);
    const double ae = std::abs(e_um[i]);
    if (period_s_ > 0) {
      if (k == next_) {  // period j_ is complete (PeriodStats::add's rule)
        peaks_.push_back(current_);
        ++j_;
        next_ = period_start_tick(fs_, period_s_, j_ + 1);
        current_ = 0;
        count_ = 0;
      }
      current_ = std::max(current_, ae);
      ++count_;
    }
    if (k >= tail_from_) tail_ = std::max(tail_, ae);
  }
}

double SteadyPeak::finish(std::int64_t ticks_done) const {
  std::vector<double> peaks = peaks_;
  // A period that ends exactly at the end of the run is complete.
  if (period_s_ > 0 && ticks_done == next_ && count_ > 0) peaks.push_back(current_);
  if (period_s_ > 0 && !peaks.empty()) {
    const Rational q = find_small_rational(fs_ * period_s_, 1000);
    const std::int64_t per_window = q.den != 0 ? q.den : 1;
    std::int64_t take = per_window;
    while (take < 3) take += per_window;
    const auto n = static_cast<std::int64_t>(peaks.size());
    take = std::min(take, n);
    double peak = 0;
    for (std::int64_t j = n - take; j < n; ++j) {
      peak = std::max(peak, peaks[static_cast<std::size_t>(j)]);
    }
    return peak;
  }
  return tail_;
}

std::int64_t period_start_tick(double fs, double period_s, std::int64_t j) {
  const Rational q = find_small_rational(fs * period_s, 1000);
  if (q.den != 0) return (j * q.num + q.den - 1) / q.den;
  return static_cast<std::int64_t>(
      std::ceil(static_cast<long double>(j) * static_cast<long double>(fs) *
                static_cast<long double>(period_s)));
}

std::vector<std::string> find_simulation_problems(const SimulationSpec& spec) {
  std::vector<std::string> out;
  const double fs = spec.sample_rate_hz;
  const bool fs_ok = std::isfinite(fs) && fs > 0;
  if (!fs_ok) out.push_back("sample_rate_hz = " + num(fs) + ": must be positive and finite (Hz)");
  if (spec.ticks <= 0) {
    out.push_back("ticks = " + std::to_string(spec.ticks) + ": must be >= 1 (samples)");
  }
  const PlantSpec& p = spec.plant;
  if (p.substeps < 1) {
    out.push_back("plant.substeps = " + std::to_string(p.substeps) + ": must be an integer >= 1");
  }
  if (!p.nonlinear) {
    const StateSpace& s = p.discrete;
    if (!s.is_discrete()) {
      out.push_back("plant.discrete.dt = " + num(s.dt()) +
                    ": the plant must be discrete (dt > 0); discretise it with c2d");
    } else if (fs_ok && p.substeps >= 1) {
      const double want = 1.0 / (fs * p.substeps);
      if (!(std::abs(s.dt() - want) <= 1e-9 * want)) {
        out.push_back("plant.discrete.dt = " + num(s.dt()) +
                      " s: must equal 1/(sample_rate_hz * "
                      "substeps) = " +
                      num(want) + " s (to 1e-9 relative)");
      }
    }
    if (s.ninputs() != 1 || s.noutputs() != 1) {
      out.push_back("plant.discrete: " + std::to_string(s.ninputs()) + " inputs, " +
                    std::to_string(s.noutputs()) + " outputs: the harness needs a SISO plant");
    }
    if (s.nstates() > 16) {
      out.push_back("plant.discrete: " + std::to_string(s.nstates()) +
                    " states: at most 16 are supported");
    }
    if (s.D().size() > 0 && s.D().cwiseAbs().maxCoeff() != 0.0) {
      out.push_back("plant.discrete.D = " + num(s.D()(0, 0)) +
                    ": must be 0 (a strictly proper plant: q[k] is read before u[k] exists)");
    }
    if (!p.initial_state.empty() && static_cast<int>(p.initial_state.size()) != s.nstates()) {
      out.push_back("plant.initial_state: " + std::to_string(p.initial_state.size()) +
                    " values for " + std::to_string(s.nstates()) + " states");
    }
  }
  if (fs_ok) {
    for (const auto& [sig, name] :
         {std::pair{&spec.input_disturbance, "input_disturbance"},
          std::pair{&spec.measurement, "measurement"}, std::pair{&spec.reference, "reference"}}) {
      for (auto& msg : find_signal_problems(*sig, fs, name)) out.push_back(msg);
    }
    if (p.substeps >= 1) {
      for (auto& msg : find_signal_problems(spec.fast_input, fs * p.substeps, "fast_input")) {
        out.push_back(msg);
      }
    }
  }
  if (!(std::isfinite(spec.sensor.resolution_um) && spec.sensor.resolution_um >= 0)) {
    out.push_back("sensor.resolution_um = " + num(spec.sensor.resolution_um) +
                  ": must be finite and >= 0 (um; 0 = no quantiser)");
  }
  if (spec.sensor.delay_samples < 0 || spec.sensor.delay_samples > kMaxSensorDelaySamples) {
    out.push_back("sensor.delay_samples = " + std::to_string(spec.sensor.delay_samples) +
                  ": must be in 0.." + std::to_string(kMaxSensorDelaySamples) + " (samples)");
  }
  if (!(std::isfinite(spec.actuator.limit_a) && spec.actuator.limit_a >= 0)) {
    out.push_back("actuator.limit_a = " + num(spec.actuator.limit_a) +
                  ": must be finite and >= 0 (A; 0 = no limit)");
  }
  if (spec.controllers.empty()) out.push_back("controllers: at least one controller is needed");
  for (std::size_t i = 0; i < spec.controllers.size(); ++i) {
    const ControllerSpec& c = spec.controllers[i];
    const std::string pre = "controllers[" + std::to_string(i) + "] (" + c.name + ")";
    if (c.name.empty()) out.push_back("controllers[" + std::to_string(i) + "].name: empty");
    for (std::size_t j = 0; j < i; ++j) {
      if (spec.controllers[j].name == c.name) {
        out.push_back(pre + ".name: '" + c.name + "' is used twice");
      }
    }
    if (!fs_ok) continue;
    const std::string key = "controllers." + c.name;
    const bool peer = c.kind == ControllerKind::kRepetitive || c.kind == ControllerKind::kAfc;
    if (c.kind == ControllerKind::kLti || c.kind == ControllerKind::kPlugin || peer) {
      if (p.substeps >= 1) {
        const std::string why = chain_problem(c, 1.0 / fs, p.substeps);
        if (!why.empty()) out.push_back(pre + "." + why);
      }
      if (c.kind == ControllerKind::kLti) continue;
    }
    if (c.kind == ControllerKind::kRepetitive) {
      const InitStatus st = check_config(c.rc, 1.0 / fs);
      if (st != InitStatus::kOk) out.push_back(pre + ".rc: " + to_string(st));
      continue;
    }
    if (c.kind == ControllerKind::kAfc) {
      const InitStatus st = check_config(c.afc, 1.0 / fs);
      if (st != InitStatus::kOk) out.push_back(pre + ".afc: " + to_string(st));
      continue;
    }
    const std::vector<Problem> found = c.kind != ControllerKind::kPid
                                           ? find_problems(c.smlc, 1.0 / fs, key)
                                           : find_problems(c.pid, 1.0 / fs, key);
    for (const Problem& pr : errors_of(found)) out.push_back(pr.to_string());
  }
  if (spec.record.decimation < 1) {
    out.push_back("record.decimation = " + std::to_string(spec.record.decimation) +
                  ": must be an integer >= 1");
  }
  if (!(std::isfinite(spec.metrics_period_s) && spec.metrics_period_s >= 0)) {
    out.push_back("metrics_period_s = " + num(spec.metrics_period_s) +
                  ": must be finite and >= 0 (s; 0 = the disturbance period)");
  } else if (fs_ok && spec.metrics_period_s > 0 && spec.metrics_period_s * fs < 2) {
    out.push_back("metrics_period_s = " + num(spec.metrics_period_s) +
                  ": must span at least 2 samples (>= " + num(2 / fs) + " s)");
  }
  const DivergenceSpec& dv = spec.divergence;
  if (!(std::isfinite(dv.bound_um) && dv.bound_um >= 0)) {
    out.push_back("divergence.bound_um = " + num(dv.bound_um) + ": must be finite and >= 0 (um)");
  }
  if (!(std::isfinite(dv.factor) && dv.factor > 0)) {
    out.push_back("divergence.factor = " + num(dv.factor) + ": must be positive and finite");
  }
  if (dv.baseline < -1 || dv.baseline >= static_cast<int>(spec.controllers.size())) {
    out.push_back("divergence.baseline = " + std::to_string(dv.baseline) +
                  ": must be -1 (auto) or a controller index < " +
                  std::to_string(spec.controllers.size()));
  }
  const int periodic = spec.input_disturbance.periodic_count();
  for (std::size_t i = 0; i < spec.events.size(); ++i) {
    const SimEvent& ev = spec.events[i];
    const std::string pre = "events[" + std::to_string(i) + "]";
    if (ev.tick < 0 || ev.tick >= spec.ticks) {
      out.push_back(pre + ".tick = " + std::to_string(ev.tick) + ": must be in 0.." +
                    std::to_string(spec.ticks - 1));
    }
    if (!std::isfinite(ev.value)) out.push_back(pre + ".value = " + num(ev.value) + ": not finite");
    switch (ev.action) {
      case EventAction::kSetControllerPeriod:
        if (ev.index < -1 || ev.index >= static_cast<int>(spec.controllers.size())) {
          out.push_back(pre + ".index = " + std::to_string(ev.index) +
                        ": must be -1 (all) or a controller index");
        }
        if (!(ev.value > 0)) {
          out.push_back(pre + ".value = " + num(ev.value) + ": the period must be > 0 (s)");
        }
        for (std::size_t c = 0; c < spec.controllers.size() && fs_ok && ev.value > 0; ++c) {
          const ControllerSpec& cs = spec.controllers[c];
          const bool learns =
              cs.kind == ControllerKind::kSmlc || cs.kind == ControllerKind::kPlugin;
          if (!learns || (ev.index != -1 && ev.index != int(c))) continue;
          if (!cs.smlc.allow_undersampled_basis && !basis_fits(cs.smlc, ev.value, 1 / fs)) {
            out.push_back(pre + ".value = " + num(ev.value) + " s: controller '" + cs.name +
                          (cs.smlc.basis == BasisKind::kFourier
                               ? "' needs T > 2 H dt (H/T below Nyquist)"
                               : "' needs T/N >= dt = " + num(1 / fs) + " s (Eq. 14, d >= 2 dt)"));
          }
        }
        break;
      case EventAction::kScaleDisturbance:
      case EventAction::kDisturbancePhaseJump:
      case EventAction::kSetDisturbanceFrequency:
        if (ev.index < -1 || ev.index >= periodic) {
          out.push_back(pre + ".index = " + std::to_string(ev.index) +
                        ": must be -1 (all) or a periodic input component index < " +
                        std::to_string(periodic));
        }
        if (ev.action == EventAction::kSetDisturbanceFrequency && !(ev.value > 0)) {
          out.push_back(pre + ".value = " + num(ev.value) + ": the frequency must be > 0 (Hz)");
        }
        break;
      case EventAction::kMeasurementDropout:
        if (ev.count < 1) {
          out.push_back(pre + ".count = " + std::to_string(ev.count) + ": must be >= 1 (ticks)");
        }
        break;
      case EventAction::kMeasurementOutlier:
        break;
      case EventAction::kSetActuatorLimit:
        if (!(ev.value >= 0)) {
          out.push_back(pre + ".value = " + num(ev.value) + ": the limit must be >= 0 (A)");
        }
        break;
    }
  }
  return out;
}

SimulationResult simulate(const SimulationSpec& spec) {
  const auto problems = find_simulation_problems(spec);
  if (!problems.empty()) {
    std::string msg = "invalid simulation:";
    for (const auto& p : problems) msg += "\n  " + p;
    throw std::invalid_argument(msg);
  }
  const double fs = spec.sample_rate_hz;
  const double dt = 1.0 / fs;
  SimulationResult out;
  out.sample_time_s = dt;
  out.ticks = spec.ticks;
  out.decimation = spec.record.decimation;
  out.metrics_period_s = metrics_period(spec);
  const std::int64_t recorded = (spec.ticks + spec.record.decimation - 1) / spec.record.decimation;
  out.time_s.resize(static_cast<std::size_t>(recorded));
  for (std::int64_t i = 0; i < recorded; ++i) {
    out.time_s[static_cast<std::size_t>(i)] = static_cast<double>(i * spec.record.decimation) / fs;
  }
  out.controllers.resize(spec.controllers.size());
  for (std::size_t i = 0; i < spec.controllers.size(); ++i) {
    ControllerResult& r = out.controllers[i];
    r.name = spec.controllers[i].name;
    r.kind = spec.controllers[i].kind;
    const auto n = static_cast<std::size_t>(recorded);
    if (spec.record.e) r.trace.e_um.reserve(n);
    if (spec.record.u) r.trace.u_a.reserve(n);
    if (spec.record.w) r.trace.w_a.reserve(n);
    if (spec.record.s) r.trace.s.reserve(n);
    if (spec.record.measurement) r.trace.y_um.reserve(n);
  }
  auto make_run = [&](int i, double bound) {
    LoopRun run{.index = i,
                .loop = make_loop(spec, spec.controllers[static_cast<std::size_t>(i)], dt),
                .stats = {},
                .has_stats = false,
                .next_record = 0,
                .sum_u2 = 0,
                .u_peak = 0,
                .peak = std::nullopt};
    std::visit([&](auto& l) { l.bound_um = bound; }, run.loop);
    if (out.metrics_period_s > 0) {
      run.has_stats = true;
      run.stats.begin(fs, out.metrics_period_s);
    }
    return run;
  };
  const int baseline = resolve_baseline(spec);
  double bound = kNoBound;
  std::vector<LoopRun> runs;
  if (spec.divergence.bound_um > 0) {
    bound = spec.divergence.bound_um;
  } else if (baseline >= 0) {
    std::vector<LoopRun> first;
    first.push_back(make_run(baseline, kNoBound));
    first.front().peak = SteadyPeak(fs, out.metrics_period_s, spec.ticks);
    run_pass(spec, first, out.controllers);
    const double peak = first.front().peak->finish(
        out.controllers[static_cast<std::size_t>(baseline)].ticks_completed);
    const double b = spec.divergence.factor * peak;
    if (std::isfinite(b) && b > 0) bound = b;
  }
  for (int i = 0; i < static_cast<int>(spec.controllers.size()); ++i) {
    if (spec.divergence.bound_um > 0 || i != baseline) runs.push_back(make_run(i, bound));
  }
  if (!runs.empty()) run_pass(spec, runs, out.controllers);
  for (LoopRun& run : runs) {
    const ControllerSpec& c = spec.controllers[static_cast<std::size_t>(run.index)];
    std::visit(
        [&](auto& l) {
          using Ctl = std::decay_t<decltype(l.controller)>;
          if constexpr (std::is_same_v<Ctl, Smlc>) {
            if (c.on_end) c.on_end(l.controller);
          } else if constexpr (std::is_same_v<Ctl, RcPeer>) {
            if (c.on_rc_end) c.on_rc_end(l.controller.learner());
          } else if constexpr (std::is_same_v<Ctl, AfcPeer>) {
            if (c.on_afc_end) c.on_afc_end(l.controller.learner());
          }
        },
        run.loop);
  }
  out.divergence_bound_um = bound == kNoBound ? std::numeric_limits<double>::infinity() : bound;
  return out;
}

}  // namespace smlc::sim
