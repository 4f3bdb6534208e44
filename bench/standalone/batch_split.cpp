// Where the batched engine's time goes (docs/performance.md, issue 15), CPU time, best of 7:
//   - the library's own loop alone, each version the machine has at its lane count
//     (batch::detail::advance_block, one lane group of the BM_BatchedSmlc workload's SMLC on
//     the paper's VCM, 1024-tick blocks);
//   - run_batch of 32 such runs at 1024, 50 000 and 150 000 ticks: the slope is the cost per
//     simulation-sample, the intercept the set-up (validation, modal forms, z tables, groups);
//   - modal_form() and an 8-lane SMLC's init() (its z table) alone.
// Build against the built library (the loop's header is private to src/batch/), from the root:
//   g++ -std=c++20 -O3 -DNDEBUG -ffp-contract=off -Iinclude -Isrc/batch
//       -isystem /usr/include/eigen3 -o /tmp/batch_split bench/standalone/batch_split.cpp
//       build/libsmlc.a -lpthread && /tmp/batch_split
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include "lane_loop.hpp"
#include "smlc/batch/batch.hpp"
#include "smlc/disturbance/disturbance.hpp"
#include "smlc/lti/modal.hpp"
#include "smlc/plant/vcm.hpp"

namespace {
using namespace smlc;
using namespace smlc::batch::detail;

double cpu() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}
template <class F>
double best_of(int reps, F f) {
  double b = 1e300;
  for (int r = 0; r < reps; ++r) {
    const double t0 = cpu();
    f();
    b = std::min(b, cpu() - t0);
  }
  return b;
}

SmlcConfig fig5() {  // the gains of BM_BatchedSmlc's workload (scenarios/fig5.toml)
  SmlcConfig c;
  c.K = 3.383e-5;
  c.Lambda = 1466;
  c.KL = 0.1;
  c.N = 25;
  c.period_s = 1.0 / 60;
  c.sp_s = 1.5 * c.period_s / c.N;
  return c;
}

batch::BatchSpec workload(std::int64_t ticks) {  // BM_BatchedSmlc's, on one thread
  batch::BatchSpec b;
  b.sample_rate_hz = 100e3;
  b.ticks = ticks;
  b.threads = 1;
  b.input_disturbance.sinusoids.push_back(eq23_disturbance(60.0, 0.01));
  for (int i = 0; i < 32; ++i) {
    batch::RunSpec r;
    VcmParameters p;
    p.gain *= 1.0 + 0.01 * (i % 5 - 2);
    p.f1_hz *= 1.0 + 0.02 * (i % 3 - 1);
    r.plant = vcm_discrete(100e3, p);
    r.controller.kind = sim::ControllerKind::kSmlc;
    r.controller.smlc = fig5();
    r.controller.smlc.K *= 1.0 + 0.02 * (i % 4);
    r.controller.smlc.KL *= 1.0 + 0.05 * (i % 7);
    r.seed = static_cast<std::uint64_t>(i);
    b.runs.push_back(r);
  }
  b.record_e = false;
  b.on_block = [](const batch::LaneBlock&) {};
  return b;
}

// The loop alone at W lanes (its version: detail::width_of), CPU time per W-lane step.
template <int W>
double loop_alone(const ModalForm<8>& f) {
  constexpr int n = 1024;
  std::vector<L<W>> d(n), m(n), r(n), e(n), u(n);
  std::vector<LStatus<W>> st(n);
  for (int i = 0; i < n; ++i) d[static_cast<std::size_t>(i)] = L<W>(0.01 * std::sin(i * 0.0037));
  const BlockIo<W> io{d.data(), m.data(), r.data(), e.data(), u.data(), st.data()};
  auto g = std::make_unique<Group<W, Smlc<W>, ModalPlant<W>>>();
  for (int l = 0; l < W; ++l) g->plant.set_lane(f, l);
  std::array<SmlcConfig, W> cf;
  cf.fill(fig5());
  if (g->ctrl.init_lanes(cf, 1e-5) != InitStatus::kOk) std::abort();
  return best_of(7,
                 [&] {
                   for (int b = 0; b < 200; ++b) {
                     BlockAccount<W> acc;
                     advance_block(*g, n, io, acc);
                   }
                 }) /
         (200.0 * n);
}
}  // namespace

int main() {
  const StateSpace ss = vcm_discrete(100e3);
  ModalForm<8> f;
  if (!modal_form(ss, f).ok) return 1;
  // Every version the machine has (SMLC_BATCH_ISA selects run_batch's below).
  for (const char* isa : {"avx512f", "avx2", "x86-64"}) {
    if (!batch::batch_isa_supported(isa)) continue;
    const int w = batch::batch_lanes(isa);
    const double t = w == 8 ? loop_alone<8>(f) : w == 4 ? loop_alone<4>(f) : loop_alone<2>(f);
    std::printf("loop alone (%s): %.1f ns per %d-lane step, %.2f ns per simulation-sample\n", isa,
                t * 1e9, w, t * 1e9 / w);
  }
  const batch::BatchSpec b0 = workload(1024), b1 = workload(50000), b2 = workload(150000);
  std::size_t sink = 0;
  const double t0 = best_of(7, [&] { sink += batch::run_batch(b0).runs.size(); });
  const double t1 = best_of(7, [&] { sink += batch::run_batch(b1).runs.size(); });
  const double t2 = best_of(3, [&] { sink += batch::run_batch(b2).runs.size(); });
  const double slope = (t2 - t1) / (100000.0 * 32);
  std::printf(
      "run_batch (%s), 32 runs: 1024 ticks %.2f ms, 50 000 %.2f ms, 150 000 %.2f ms: "
      "%.2f ns per simulation-sample, set-up %.2f ms\n",
      batch::batch_isa(), t0 * 1e3, t1 * 1e3, t2 * 1e3, slope * 1e9,
      (t1 - slope * 50000 * 32) * 1e3);
  ModalForm<8> f2;
  std::printf("modal_form: %.3f ms; 8-lane SMLC init (z table): %.3f ms (%zu)\n",
              1e3 * best_of(7, [&] { (void)modal_form(ss, f2); }),
              1e3 * best_of(7,
                            [&] {
                              auto s = std::make_unique<Smlc<8>>();
                              (void)s->init(fig5(), 1e-5);
                            }),
              sink);
}
