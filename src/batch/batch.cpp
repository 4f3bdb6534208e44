#include "smlc/batch/batch.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <type_traits>

#include "lane_loop.hpp"
#include "smlc/control/validate.hpp"
#include "smlc/lti/modal.hpp"

namespace smlc::batch {
namespace {

using detail::BlockAccount;
using detail::BlockIo;
using detail::DensePlant;
using detail::Group;
using detail::L;
using detail::LStatus;
using detail::ModalPlant;
using detail::Pid;
using detail::Smlc;
using Form = ModalForm<8>;
// Ticks per block. The block's lane buffers (input, measurement, reference, e, u: 64 bytes a
// tick each) are 80 KiB at 256 ticks, where 1024 (the single simulator's block) made 320 KiB
// that a consumer of on_block writing elsewhere pushed out of the cache between blocks
// (BM_BatchedSmlc/1, same run: 256 ticks 2.8x the single loop, 128 2.7x, 512 2.3x, 1024 2.6x).
// The bits do not depend on it (the tests compare with the simulator's 1024-tick blocks).
constexpr std::int64_t kBlock = 256;
constexpr double kNoBound = std::numeric_limits<double>::max();

// W Eigen matrices seen as one matrix of lanes (for DiscreteLtiStepper<L<W>>::init).
template <int W>
struct LanePack {
  std::array<const Matrix*, W> m{};
  [[nodiscard]] Eigen::Index rows() const { return m[0]->rows(); }
  [[nodiscard]] Eigen::Index cols() const { return m[0]->cols(); }
  [[nodiscard]] L<W> operator()(Eigen::Index i, Eigen::Index j) const {
    L<W> x;
    for (int l = 0; l < W; ++l) x.set(l, (*m[static_cast<std::size_t>(l)])(i, j));
    return x;
  }
};

// Whether a signal is the same for every seed: no noise (shaped noise draws from the seed too).
bool seed_free(const SignalSpec& spec) { return !spec.draws_noise(); }

// Per-lane generators of one signal. A signal without noise is the same for every seed: it is
// generated once for the group, by a copy of the batch's generator `shared` (its tables built
// once per batch, not once per group); a signal without any component is 0, written once.
// Lanes whose runs have the same seed draw the same noise: one generator serves them all (the
// lanes of a gain sweep draw their noise once per group, not once per lane).
// A lane may instead read its run's noise from a tape (BatchSpec::tapes: `replay`), and a lane
// that draws may record what it draws into its run's tape (`record`).
template <int W>
struct LaneSignal {
  std::vector<SignalGenerator> gen;
  std::array<int, W> source{};  // the generator of each lane (-1: its tape)
  std::array<const double*, W> replay{};
  std::array<std::vector<double>*, W> record{};
  bool broadcast = false;  // one generator serves every lane (none reads a tape)
  std::int64_t pos = 0;
  std::vector<double> buf;
  bool zero = false;
  bool written = false;

  LaneSignal(const SignalSpec& spec, double fs, const std::array<std::uint64_t, W>& seeds,
             const char* name, const SignalGenerator* shared,
             const std::array<const double*, W>& replay_from = {},
             const std::array<std::vector<double>*, W>& record_into = {})
      : buf(static_cast<std::size_t>(kBlock)) {
    if (shared != nullptr) {
      zero = shared->empty();
      if (!zero) gen.push_back(*shared);
      broadcast = true;
      return;
    }
    const bool one = seed_free(spec);
    std::array<std::uint64_t, W> seed_of{};
    for (int l = 0; l < (one ? 1 : W); ++l) {
      if (!one && replay_from[static_cast<std::size_t>(l)] != nullptr) {
        source[static_cast<std::size_t>(l)] = -1;
        replay[static_cast<std::size_t>(l)] = replay_from[static_cast<std::size_t>(l)];
        continue;
      }
      if (!one) record[static_cast<std::size_t>(l)] = record_into[static_cast<std::size_t>(l)];
      const std::uint64_t seed = seeds[static_cast<std::size_t>(l)];
      const auto same = std::find(seed_of.begin(), seed_of.begin() + gen.size(), seed);
      if (same != seed_of.begin() + gen.size()) {
        source[static_cast<std::size_t>(l)] = static_cast<int>(same - seed_of.begin());
        continue;
      }
      source[static_cast<std::size_t>(l)] = static_cast<int>(gen.size());
      seed_of[gen.size()] = seed;
      gen.emplace_back(spec, fs, seed, name);
    }
    broadcast = gen.size() == 1 &&
                std::all_of(replay.begin(), replay.end(), [](const double* t) { return !t; });
  }
  void fill(std::int64_t n, L<W>* out) {
    const auto sz = static_cast<std::size_t>(n);
    if (zero) {
      // The first block is the longest: later blocks read inside what it wrote.
      if (!written) std::fill(out, out + sz, L<W>(0.0));
      written = true;
      return;
    }
    for (std::size_t g = 0; g < gen.size(); ++g) {
      gen[g].fill(std::span<double>(buf.data(), sz));
      if (broadcast) {
        for (std::size_t i = 0; i < sz; ++i) out[i] = L<W>(buf[i]);
      }
      for (int l = 0; l < W; ++l) {
        if (source[static_cast<std::size_t>(l)] != static_cast<int>(g)) continue;
        if (!broadcast) {
          for (std::size_t i = 0; i < sz; ++i) out[i].set(l, buf[i]);
        }
        if (std::vector<double>* r = record[static_cast<std::size_t>(l)]) {
          r->insert(r->end(), buf.data(), buf.data() + sz);
        }
      }
    }
    for (int l = 0; l < W; ++l) {
      const double* t = replay[static_cast<std::size_t>(l)];
      if (t == nullptr) continue;
      for (std::size_t i = 0; i < sz; ++i) out[i].set(l, t[static_cast<std::size_t>(pos) + i]);
    }
    pos += n;
  }
};

// What a lane's run accumulates (sim::simulate's run_pass, for one controller).
struct LaneAccount {
  bool running = true;
  std::int64_t next_record = 0;
  double sum_u2 = 0.0;
  double u_peak = 0.0;
};

// table_from (SMLC only): a controller whose z table the group's copies (see run_batch).
template <int W, class Ctrl>
void init_controller(Ctrl& c, const BatchSpec& spec, const std::array<std::size_t, W>& idx,
                     double dt, const Smlc<W>* table_from) {
  InitStatus st = InitStatus::kOk;
  if constexpr (std::is_same_v<Ctrl, Pid<W>>) {
    std::array<PidConfig, W> cfg;
    for (int l = 0; l < W; ++l) cfg[l] = spec.runs[idx[l]].controller.pid;
    st = c.init_lanes(cfg, dt);
    (void)table_from;
  } else {
    std::array<SmlcConfig, W> cfg;
    for (int l = 0; l < W; ++l) cfg[l] = spec.runs[idx[l]].controller.smlc;
    st = c.init_lanes(cfg, dt, table_from);
  }
  if (st != InitStatus::kOk) {
    // find_batch_problems and the grouping check everything init_lanes() checks.
    throw std::logic_error(std::string("smlc: batch controller init refused a validated group: ") +
                           to_string(st));
  }
}

// Sets up the group's plant lanes (dense: the matrices; modal: each run's form).
template <int W>
void init_plant(DensePlant<W>& plant, const BatchSpec& spec, const std::array<std::size_t, W>& idx,
                const std::vector<Form>& /*forms*/) {
  LanePack<W> a, b, c, d;
  for (int l = 0; l < W; ++l) {
    const StateSpace& p = spec.runs[idx[static_cast<std::size_t>(l)]].plant;
    a.m[l] = &p.A();
    b.m[l] = &p.B();
    c.m[l] = &p.C();
    d.m[l] = &p.D();
  }
  if (!plant.init(a, b, c, d)) throw std::logic_error("smlc: batch plant init failed");
}
template <int W>
void init_plant(ModalPlant<W>& plant, const BatchSpec& /*spec*/,
                const std::array<std::size_t, W>& idx, const std::vector<Form>& forms) {
  for (int l = 0; l < W; ++l) {
    if (!plant.set_lane(forms[idx[static_cast<std::size_t>(l)]], l)) {
      throw std::logic_error("smlc: batch modal plant init failed");
    }
  }
}

// Appends lane l's recorded samples of the block starting at tick k0, up to tick k0 + done.
template <int W>
void record_lane(const BatchSpec& spec, int l, std::int64_t k0, std::int64_t done,
                 const std::vector<L<W>>& be, const std::vector<L<W>>& bu, LaneAccount& ac,
                 RunResult& res) {
  const std::int64_t first = ac.next_record;
  if (first >= k0 + done) return;
  const auto count = static_cast<std::size_t>((k0 + done - 1 - first) / spec.decimation + 1);
  const auto grow = [&](std::vector<double>& v, const std::vector<L<W>>& src) {
    const std::size_t at = v.size();
    v.resize(at + count);
    for (std::size_t j = 0; j < count; ++j) {
      v[at + j] = src[static_cast<std::size_t>(first - k0) +
                      j * static_cast<std::size_t>(spec.decimation)][l];
    }
  };
  if (spec.record_e) grow(res.e_um, be);
  if (spec.record_u) grow(res.u_a, bu);
  ac.next_record = first + static_cast<std::int64_t>(count) * spec.decimation;
}

// The accounting of a block in which every real lane is running and stays within the bound
// (the common case), from the loop's lane sums (BlockAccount: per lane the same operations in
// the same order as sim::simulate: sum of u^2 tick by tick, peak |u|) and the status counts.
// Returns false (nothing done) when a lane stopped before or stops in this block: the per-lane
// path handles that.
template <int W>
bool account_block(const BatchSpec& spec, const std::array<std::size_t, W>& idx, int real,
                   std::int64_t k0, std::int64_t n, const std::vector<L<W>>& be,
                   const std::vector<L<W>>& bu, const std::vector<LStatus<W>>& bst,
                   const BlockAccount<W>& lanes_acc, std::array<LaneAccount, W>& acc,
                   std::vector<RunResult>& results) {
  for (int l = 0; l < real; ++l) {
    if (!acc[static_cast<std::size_t>(l)].running || !lanes_acc.ok[l]) return false;
  }
  std::array<std::int64_t, W> nonfinite{}, saturated{};
  for (std::int64_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    // The W statuses as one word: all kOk (0) in the common case.
    std::conditional_t<W == 8, std::uint64_t,
                       std::conditional_t<W == 4, std::uint32_t, std::uint16_t>>
        word = 0;
    static_assert(sizeof(LStatus<W>) == sizeof(word) && StepStatus::kOk == StepStatus{0});
    std::memcpy(&word, bst[k].data(), sizeof word);
    if (word == 0) continue;
    for (int l = 0; l < W; ++l) {
      nonfinite[l] += bst[k][l] == StepStatus::kNonFiniteInput;
      saturated[l] += bst[k][l] == StepStatus::kSaturated;
    }
  }
  for (int l = 0; l < real; ++l) {
    LaneAccount& ac = acc[static_cast<std::size_t>(l)];
    RunResult& res = results[idx[static_cast<std::size_t>(l)]];
    ac.sum_u2 = lanes_acc.sum_u2[l];
    ac.u_peak = lanes_acc.u_peak[l];
    res.nonfinite_measurements += nonfinite[l];
    res.saturated_ticks += saturated[l];
    record_lane<W>(spec, l, k0, n, be, bu, ac, res);
    res.ticks_completed = k0 + n;
  }
  return true;
}

// What the groups of a batch share, built once by run_batch (besides the z tables, passed to
// each group): the generators of the signals that do not depend on the seed.
struct Shared {
  std::array<std::optional<SignalGenerator>, 3> signal;  // input, measurement, reference
  // Per signal and run (BatchSpec::tapes): the tape values a run reads, or the tape signal it
  // records into (at most one per tape); null: it draws.
  std::array<std::vector<const double*>, 3> replay;
  std::array<std::vector<std::vector<double>*>, 3> record;
};

// A worker's block buffers, reused by every group it runs: a group's own, zeroed and touched
// for the first time, cost a fifth of a short batch (memset and page faults in a profile).
template <int W>
struct Workspace {
  std::vector<L<W>> d, m, r, e, u;
  std::vector<LStatus<W>> st;
  std::vector<double> lane_e, lane_u;  // W x kBlock: each lane's block for on_block, by lane
  Workspace()
      : d(kBlock),
        m(kBlock),
        r(kBlock),
        e(kBlock),
        u(kBlock),
        st(kBlock),
        lane_e(static_cast<std::size_t>(W * kBlock)),
        lane_u(lane_e.size()) {}
};

// Runs one lane group: runs idx[0..real) (spare lanes repeat the last one).
template <int W, class Ctrl, class Plant>
void run_group(const BatchSpec& spec, const std::vector<Form>& forms,
               const std::array<std::size_t, W>& idx, int real, const Shared& shared,
               const Smlc<W>* table_from, Workspace<W>& ws, std::vector<RunResult>& results) {
  const double fs = spec.sample_rate_hz;
  const double dt = 1.0 / fs;
  auto group = std::make_unique<Group<W, Ctrl, Plant>>();
  Group<W, Ctrl, Plant>& g = *group;
  init_plant<W>(g.plant, spec, idx, forms);
  init_controller<W>(g.ctrl, spec, idx, dt, table_from);
  g.sensor.resolution_um = spec.sensor.resolution_um;
  g.sensor.inv_resolution = spec.sensor.resolution_um > 0 ? 1.0 / spec.sensor.resolution_um : 0.0;
  g.sensor.delay = spec.sensor.delay_samples;
  g.limit_a = spec.actuator.limit_a;
  g.substeps = spec.substeps;

  std::array<std::uint64_t, W> seeds{};
  for (int l = 0; l < W; ++l) seeds[l] = spec.runs[idx[l]].seed;
  const auto sig = [&](std::size_t i) { return shared.signal[i] ? &*shared.signal[i] : nullptr; };
  // Each lane's tape, spare lanes none (they repeat a real run, which records alone).
  std::array<std::array<const double*, W>, 3> replay{};
  std::array<std::array<std::vector<double>*, W>, 3> record{};
  for (std::size_t s = 0; s < 3; ++s) {
    if (shared.replay[s].empty()) continue;
    for (int l = 0; l < real; ++l) {
      replay[s][static_cast<std::size_t>(l)] = shared.replay[s][idx[static_cast<std::size_t>(l)]];
      record[s][static_cast<std::size_t>(l)] = shared.record[s][idx[static_cast<std::size_t>(l)]];
    }
    // A spare lane reads what its run reads (else it would draw again what the run reads).
    for (int l = real; l < W; ++l) {
      replay[s][static_cast<std::size_t>(l)] = replay[s][static_cast<std::size_t>(real - 1)];
    }
  }
  LaneSignal<W> gin(spec.input_disturbance, fs, seeds, "input_disturbance", sig(0), replay[0],
                    record[0]);
  LaneSignal<W> gmeas(spec.measurement, fs, seeds, "measurement", sig(1), replay[1], record[1]);
  LaneSignal<W> gref(spec.reference, fs, seeds, "reference", sig(2), replay[2], record[2]);

  const auto nb = static_cast<std::size_t>(kBlock);
  std::vector<L<W>>&bd = ws.d, &bm = ws.m, &br = ws.r, &be = ws.e, &bu = ws.u;
  std::vector<LStatus<W>>& bst = ws.st;
  const BlockIo<W> io{bd.data(), bm.data(), br.data(), be.data(), bu.data(), bst.data()};
  L<W> bounds;  // per lane (a run's own bound, else the batch's), as simulate() is given it
  for (int l = 0; l < W; ++l) {
    const std::optional<double>& own = spec.runs[idx[static_cast<std::size_t>(l)]].bound_um;
    const double b = own ? *own : spec.bound_um;
    bounds.set(l, b > 0 ? b : kNoBound);
  }
  constexpr double kMax = std::numeric_limits<double>::max();
  std::array<LaneAccount, W> acc{};
  std::array<std::int64_t, W> lane_done{};
  // Each running lane's values of the block, streamed to on_block: the block's lane vectors
  // turned into one array per lane in one pass (one pass per lane read the block W times).
  const auto stream = [&](std::int64_t k0) {
    if (!spec.on_block) return;
    const auto most =
        static_cast<std::size_t>(*std::max_element(lane_done.begin(), lane_done.begin() + real));
    double* __restrict ce = ws.lane_e.data();
    double* __restrict cu = ws.lane_u.data();
    for (std::size_t i = 0; i < most; ++i) {
      for (std::size_t l = 0; l < static_cast<std::size_t>(W); ++l) {
        ce[l * nb + i] = be[i][static_cast<int>(l)];
        cu[l * nb + i] = bu[i][static_cast<int>(l)];
      }
    }
    for (int l = 0; l < real; ++l) {
      const auto done = static_cast<std::size_t>(lane_done[static_cast<std::size_t>(l)]);
      if (done == 0) continue;
      const std::size_t at = static_cast<std::size_t>(l) * nb;
      spec.on_block(LaneBlock{.run = idx[static_cast<std::size_t>(l)],
                              .first_tick = k0,
                              .e_um = {ce + at, done},
                              .u_a = {cu + at, done}});
    }
  };
  for (std::int64_t k0 = 0; k0 < spec.ticks; k0 += kBlock) {
    const std::int64_t n = std::min(kBlock, spec.ticks - k0);
    gin.fill(n, bd.data());
    gmeas.fill(n, bm.data());
    gref.fill(n, br.data());
    // The loop's sums start from each lane's totals so far (spare lanes: their run's).
    BlockAccount<W> lanes_acc;
    lanes_acc.bound = bounds;
    for (int l = 0; l < W; ++l) {
      const LaneAccount& ac = acc[static_cast<std::size_t>(std::min(l, real - 1))];
      lanes_acc.sum_u2.set(l, ac.sum_u2);
      lanes_acc.u_peak.set(l, ac.u_peak);
    }
    detail::advance_block(g, n, io, lanes_acc);
    if (account_block<W>(spec, idx, real, k0, n, be, bu, bst, lanes_acc, acc, results)) {
      lane_done.fill(n);
      stream(k0);
      continue;
    }
    bool any_running = false;
    for (int l = 0; l < real; ++l) {
      LaneAccount& ac = acc[static_cast<std::size_t>(l)];
      lane_done[static_cast<std::size_t>(l)] = 0;
      if (!ac.running) continue;
      RunResult& res = results[idx[static_cast<std::size_t>(l)]];
      const double bound = bounds[l];
      std::int64_t done = n;
      for (std::int64_t i = 0; i < n; ++i) {
        const double e = be[static_cast<std::size_t>(i)][l];
        const double u = bu[static_cast<std::size_t>(i)][l];
        // sim::ClosedLoop::check
        const double ae = std::abs(e);
        if (!(ae <= bound && std::abs(u) <= kMax)) {
          ac.running = false;
          res.status = sim::RunStatus::kDiverged;
          res.diverged_at_s = static_cast<double>(k0 + i) / fs;  // as sim::simulate: tick / fs
          res.diverged_cause = (ae <= kMax && std::abs(u) <= kMax)
                                   ? sim::DivergenceCause::kBound
                                   : sim::DivergenceCause::kNonFinite;
          done = i;
          break;
        }
        const StepStatus st = bst[static_cast<std::size_t>(i)][static_cast<std::size_t>(l)];
        res.nonfinite_measurements += st == StepStatus::kNonFiniteInput;
        res.saturated_ticks += st == StepStatus::kSaturated;
        ac.sum_u2 += u * u;
        ac.u_peak = std::max(ac.u_peak, std::abs(u));
      }
      record_lane<W>(spec, l, k0, done, be, bu, ac, res);
      res.ticks_completed = k0 + done;
      lane_done[static_cast<std::size_t>(l)] = done;
      any_running = any_running || ac.running;
    }
    stream(k0);
    if (!any_running) break;
  }
  for (int l = 0; l < real; ++l) {
    RunResult& res = results[idx[static_cast<std::size_t>(l)]];
    const LaneAccount& ac = acc[static_cast<std::size_t>(l)];
    const auto n = static_cast<double>(std::max<std::int64_t>(res.ticks_completed, 1));
    res.u_rms_a = std::sqrt(ac.sum_u2 / n);
    res.u_peak_a = ac.u_peak;
  }
}

// Runs that may share a lane group: same controller kind and structure, same plant size and
// realisation (modal or dense, from modal_ok).
bool same_group(const RunSpec& a, const RunSpec& b, bool modal_a, bool modal_b) {
  if (a.controller.kind != b.controller.kind) return false;
  if (a.plant.nstates() != b.plant.nstates() || modal_a != modal_b) return false;
  if (a.controller.kind == sim::ControllerKind::kPid) {
    return (a.controller.pid.u_limit_a > 0) == (b.controller.pid.u_limit_a > 0);
  }
  const SmlcConfig& x = a.controller.smlc;
  const SmlcConfig& y = b.controller.smlc;
  return x.N == y.N && x.basis == y.basis && x.period_s == y.period_s && x.sp_s == y.sp_s &&
         x.kernel_normalization == y.kernel_normalization && x.lead_samples == y.lead_samples &&
         x.allow_undersampled_basis == y.allow_undersampled_basis &&
         x.max_table_entries == y.max_table_entries &&
         (x.boundary_layer > 0) == (y.boundary_layer > 0) && (x.u_limit_a > 0) == (y.u_limit_a > 0);
}

template <int W>
struct GroupPlan {
  std::array<std::size_t, W> idx{};
  int real = 0;
  sim::ControllerKind kind = sim::ControllerKind::kPid;
  bool modal = false;
};

// forms[i]: run i's modal form; modal_ok[i]: whether it verified (sim::init_lti_plant's rule).
template <int W>
std::vector<GroupPlan<W>> plan_groups(const BatchSpec& spec, const std::vector<char>& modal_ok) {
  std::vector<std::vector<std::size_t>> classes;
  for (std::size_t i = 0; i < spec.runs.size(); ++i) {
    auto it = std::find_if(classes.begin(), classes.end(), [&](const auto& cls) {
      return same_group(spec.runs[cls.front()], spec.runs[i], modal_ok[cls.front()] != 0,
                        modal_ok[i] != 0);
    });
    if (it == classes.end()) {
      classes.push_back({i});
    } else {
      it->push_back(i);
    }
  }
  std::vector<GroupPlan<W>> plans;
  for (const auto& cls : classes) {
    for (std::size_t first = 0; first < cls.size(); first += W) {
      GroupPlan<W> p;
      p.kind = spec.runs[cls[first]].controller.kind;
      p.modal = modal_ok[cls[first]] != 0;
      p.real = static_cast<int>(std::min<std::size_t>(W, cls.size() - first));
      for (int l = 0; l < W; ++l) {
        p.idx[static_cast<std::size_t>(l)] = cls[first + std::min<std::size_t>(l, p.real - 1)];
      }
      plans.push_back(p);
    }
  }
  return plans;
}

// Plans and runs the batch's lane groups at W lanes (the lane count of the loop's version).
template <int W>
void run_at(const BatchSpec& spec, const std::vector<Form>& forms,
            const std::vector<char>& modal_ok, const Shared& shared, BatchResult& out) {
  const std::vector<GroupPlan<W>> plans = plan_groups<W>(spec, modal_ok);
  out.groups = static_cast<int>(plans.size());
  // The z table once per class of SMLC groups with the same table (a seed sweep: once), in a
  // controller of its own that each group's copies it from.
  std::vector<std::unique_ptr<Smlc<W>>> tables;
  std::vector<const Smlc<W>*> table_of(plans.size(), nullptr);  // per group plan (null: PD)
  for (std::size_t gi = 0; gi < plans.size(); ++gi) {
    if (plans[gi].kind != sim::ControllerKind::kSmlc) continue;
    const SmlcConfig& c = spec.runs[plans[gi].idx[0]].controller.smlc;
    auto it = std::find_if(tables.begin(), tables.end(),
                           [&](const auto& t) { return Smlc<W>::same_table(t->config(), c); });
    if (it == tables.end()) {
      tables.push_back(std::make_unique<Smlc<W>>());
      if (tables.back()->init(c, out.sample_time_s) != InitStatus::kOk) {
        throw std::logic_error("smlc: batch controller init refused a validated run");
      }
      it = std::prev(tables.end());
    }
    table_of[gi] = it->get();
  }
  int threads =
      spec.threads == 0 ? static_cast<int>(std::thread::hardware_concurrency()) : spec.threads;
  threads = std::clamp(threads, 1, std::max(1, out.groups));
  // Each group writes only its own runs' results: no sharing between the workers.
  auto work = [&](int t) {
    Workspace<W> ws;
    for (std::size_t gi = static_cast<std::size_t>(t); gi < plans.size();
         gi += static_cast<std::size_t>(threads)) {
      const GroupPlan<W>& p = plans[gi];
      const bool pid = p.kind == sim::ControllerKind::kPid;
      if (pid && p.modal) {
        run_group<W, Pid<W>, ModalPlant<W>>(spec, forms, p.idx, p.real, shared, nullptr, ws,
                                            out.runs);
      } else if (pid) {
        run_group<W, Pid<W>, DensePlant<W>>(spec, forms, p.idx, p.real, shared, nullptr, ws,
                                            out.runs);
      } else if (p.modal) {
        const Smlc<W>* t = table_of[gi];
        run_group<W, Smlc<W>, ModalPlant<W>>(spec, forms, p.idx, p.real, shared, t, ws, out.runs);
      } else {
        const Smlc<W>* t = table_of[gi];
        run_group<W, Smlc<W>, DensePlant<W>>(spec, forms, p.idx, p.real, shared, t, ws, out.runs);
      }
    }
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(threads));
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        try {
          work(t);
        } catch (...) {
          errors[static_cast<std::size_t>(t)] = std::current_exception();
        }
      });
    }
    for (auto& th : pool) th.join();
    for (auto& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  }
}

}  // namespace

namespace {

constexpr std::array<const char*, 3> kIsaNames = {"x86-64", "avx2", "avx512f"};  // by detail::Isa

// The version of the loop a name asks for, if the name is one.
std::optional<detail::Isa> isa_of(std::string_view name) {
  for (std::size_t i = 0; i < kIsaNames.size(); ++i) {
    if (name == kIsaNames[i]) return static_cast<detail::Isa>(i);
  }
  return std::nullopt;
}

// The best version this machine can run (the sanitizer build compiles the baseline only).
detail::Isa best_isa() noexcept {
#if defined(SMLC_SANITIZE)
  return detail::Isa::kBaseline;
#else
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return detail::Isa::kAvx512;
  if (__builtin_cpu_supports("avx2")) return detail::Isa::kAvx2;
  return detail::Isa::kBaseline;
#endif
}

// The version a batch runs: BatchSpec::isa, else SMLC_BATCH_ISA, else the best. `problem` gets
// what is wrong with the one asked for (an unknown name, or one the machine cannot run).
detail::Isa resolve_isa(const std::string& requested, std::string* problem) {
  std::string name = requested;
  std::string key = "isa";
  if (name.empty()) {
    const char* env = std::getenv("SMLC_BATCH_ISA");
    if (env == nullptr || *env == '\0') return best_isa();
    name = env;
    key = "SMLC_BATCH_ISA (environment)";
  }
  const std::optional<detail::Isa> isa = isa_of(name);
  if (!isa) {
    if (problem) *problem = key + " = '" + name + "': one of avx512f, avx2, x86-64";
    return best_isa();
  }
  if (static_cast<int>(*isa) > static_cast<int>(best_isa())) {
    if (problem) {
      *problem = key + " = " + name + ": this machine (or build) runs at most " +
                 kIsaNames[static_cast<std::size_t>(best_isa())];
    }
    return best_isa();
  }
  return *isa;
}

}  // namespace

const char* batch_isa() noexcept {
  try {
    return kIsaNames[static_cast<std::size_t>(resolve_isa("", nullptr))];
  } catch (...) {
    return kIsaNames[static_cast<std::size_t>(best_isa())];
  }
}

int batch_lanes(std::string_view isa) noexcept {
  const std::optional<detail::Isa> v = isa_of(isa.empty() ? std::string_view(batch_isa()) : isa);
  return v ? detail::width_of(*v) : 0;
}

std::string batch_isa_problem(std::string_view isa) {
  std::string problem;
  (void)resolve_isa(std::string(isa), &problem);
  return problem;
}

bool batch_isa_supported(std::string_view isa) noexcept {
  const std::optional<detail::Isa> v = isa_of(isa);
  return v && static_cast<int>(*v) <= static_cast<int>(best_isa());
}

sim::SimulationSpec as_simulation(const BatchSpec& spec, std::size_t run) {
  const RunSpec& r = spec.runs.at(run);
  sim::SimulationSpec s;
  s.plant.discrete = r.plant;
  s.plant.substeps = spec.substeps;
  s.sample_rate_hz = spec.sample_rate_hz;
  s.ticks = spec.ticks;
  s.input_disturbance = spec.input_disturbance;
  s.measurement = spec.measurement;
  s.reference = spec.reference;
  s.sensor = spec.sensor;
  s.actuator = spec.actuator;
  s.controllers = {r.controller};
  if (s.controllers[0].name.empty()) s.controllers[0].name = "run";
  s.record.e = spec.record_e;
  s.record.u = spec.record_u;
  s.record.decimation = spec.decimation;
  s.divergence.bound_um = r.bound_um ? *r.bound_um : spec.bound_um;
  s.seed = r.seed;
  return s;
}

std::vector<std::string> find_batch_problems(const BatchSpec& spec) {
  std::vector<std::string> out;
  if (spec.runs.empty()) out.push_back("runs: at least one run is needed");
  if (spec.threads < 0) {
    out.push_back("threads = " + std::to_string(spec.threads) +
                  ": must be >= 0 (0 = one per hardware thread)");
  }
  if (!spec.tapes.empty() && spec.tapes.size() != spec.runs.size()) {
    out.push_back("tapes: " + std::to_string(spec.tapes.size()) + " for " +
                  std::to_string(spec.runs.size()) + " runs: none or one per run");
  }
  std::string isa_problem;
  (void)resolve_isa(spec.isa, &isa_problem);
  if (!isa_problem.empty()) out.push_back(isa_problem);
  // Each run is checked as the simulation it stands for; what all runs share (rate, length,
  // signals, sensor, actuator, recording, bound) is reported once, from run 0.
  for (std::size_t i = 0; i < spec.runs.size(); ++i) {
    const sim::ControllerKind kind = spec.runs[i].controller.kind;
    if (kind != sim::ControllerKind::kPid && kind != sim::ControllerKind::kSmlc) {
      out.push_back("runs[" + std::to_string(i) +
                    "]: controller.kind: the batched engine runs pd/pid and smlc controllers "
                    "(an lti chain or a learning plug-in runs in the simulator)");
      continue;
    }
    sim::SimulationSpec s = as_simulation(spec, i);
    for (const std::string& m : sim::find_simulation_problems(s)) {
      const bool own = m.rfind("plant", 0) == 0 || m.rfind("controllers", 0) == 0;
      if (own) {
        out.push_back("runs[" + std::to_string(i) + "]: " + m);
      } else if (i == 0) {
        out.push_back(m);
      }
    }
  }
  return out;
}

BatchResult run_batch(const BatchSpec& spec) {
  const auto problems = find_batch_problems(spec);
  if (!problems.empty()) {
    std::string msg = "invalid batch:";
    for (const auto& p : problems) msg += "\n  " + p;
    throw std::invalid_argument(msg);
  }
  BatchResult out;
  out.sample_time_s = 1.0 / spec.sample_rate_hz;
  out.ticks = spec.ticks;
  out.decimation = spec.decimation;
  out.runs.resize(spec.runs.size());
  const std::int64_t recorded = (spec.ticks + spec.decimation - 1) / spec.decimation;
  for (RunResult& r : out.runs) {
    if (spec.record_e) r.e_um.reserve(static_cast<std::size_t>(recorded));
    if (spec.record_u) r.u_a.reserve(static_cast<std::size_t>(recorded));
  }
  std::vector<Form> forms(spec.runs.size());
  std::vector<char> modal_ok(spec.runs.size());
  // The modal form of each distinct plant once (a seed sweep runs one plant in every lane):
  // runs whose matrices have the same bits share it.
  std::map<std::string, std::size_t> first_with;
  for (std::size_t i = 0; i < spec.runs.size(); ++i) {
    const StateSpace& p = spec.runs[i].plant;
    const auto [it, fresh] = first_with.emplace(realisation_key(p), i);
    if (fresh) {
      modal_ok[i] = modal_form(p, forms[i]).ok ? 1 : 0;
    } else {
      forms[i] = forms[it->second];
      modal_ok[i] = modal_ok[it->second];
    }
  }
  Shared shared;
  // The signals that do not depend on the seed: one generator for the batch, copied by each
  // group (the same samples: a copy of a fresh generator is a fresh generator).
  const std::array<const SignalSpec*, 3> signals = {&spec.input_disturbance, &spec.measurement,
                                                    &spec.reference};
  const std::array<const char*, 3> signal_names = {"input_disturbance", "measurement", "reference"};
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (seed_free(*signals[i])) {
      shared.signal[i].emplace(*signals[i], spec.sample_rate_hz, spec.runs[0].seed,
                               signal_names[i]);
    }
  }
  // The tapes' roles, decided before any run so that no tape is read while it is written: a
  // complete tape of the run's seed is read; an empty one is recorded by the first run with it.
  if (!spec.tapes.empty()) {
    const auto ticks = static_cast<std::size_t>(spec.ticks);
    for (std::size_t i = 0; i < signals.size(); ++i) {
      if (seed_free(*signals[i])) continue;
      shared.replay[i].assign(spec.runs.size(), nullptr);
      shared.record[i].assign(spec.runs.size(), nullptr);
      std::vector<const NoiseTape*> claimed;
      for (std::size_t r = 0; r < spec.runs.size(); ++r) {
        NoiseTape* t = spec.tapes[r];
        if (t == nullptr || t->seed != spec.runs[r].seed) continue;
        std::vector<double>& v = t->signal[i];
        if (v.size() == ticks) {
          shared.replay[i][r] = v.data();
        } else if (v.empty() && std::find(claimed.begin(), claimed.end(), t) == claimed.end()) {
          claimed.push_back(t);
          v.reserve(ticks);
          shared.record[i][r] = &v;
        }
      }
    }
  }
  const detail::Isa isa = resolve_isa(spec.isa, nullptr);
  out.isa = kIsaNames[static_cast<std::size_t>(isa)];
  out.lanes = detail::width_of(isa);
#if defined(SMLC_SANITIZE)
  run_at<detail::width_of(detail::Isa::kBaseline)>(spec, forms, modal_ok, shared, out);
#else
  switch (isa) {
    case detail::Isa::kAvx512:
      run_at<detail::width_of(detail::Isa::kAvx512)>(spec, forms, modal_ok, shared, out);
      break;
    case detail::Isa::kAvx2:
      run_at<detail::width_of(detail::Isa::kAvx2)>(spec, forms, modal_ok, shared, out);
      break;
    case detail::Isa::kBaseline:
      run_at<detail::width_of(detail::Isa::kBaseline)>(spec, forms, modal_ok, shared, out);
      break;
  }
#endif
  return out;
}

}  // namespace smlc::batch
