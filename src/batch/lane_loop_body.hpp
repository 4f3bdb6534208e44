#pragma once
// The batched engine's per-sample loop (included by the lane_loop_*.cpp files, one per kind of
// lane group, so that each compiles on its own: the clones of the SMLC loop are what GCC takes
// longest over). Private to src/batch/.
#include "lane_loop.hpp"

namespace smlc::batch::detail {

// sim::ClosedLoop::tick, operation for operation, on W lanes. K > 0 (SMLC only): the
// controller's step_fixed<K, plain law>(), its dispatch taken once for the block by
// advance_block() (the same code as step(), so the same bits); K = 0: step(). The block's
// buffers are distinct arrays, none inside the group: restrict lets the compiler keep the
// group's state in registers across their stores (measured: 52 -> 40 ns per 8-lane step).
template <int K, int W, class Ctrl, class Plant>
inline void advance(Group<W, Ctrl, Plant>& g, std::int64_t n, const BlockIo<W>& io,
                    BlockAccount<W>& acc) noexcept {
  using L = detail::L<W>;
  const L hi(g.limit_a);
  const L lo(-g.limit_a);
  const bool limited = g.limit_a > 0;
  const bool sensed = g.sensor.resolution_um > 0 || g.sensor.delay > 0;
  const int substeps = g.substeps;
  const L bound = acc.bound;
  const L finite_max(std::numeric_limits<double>::max());
  L sum_u2 = acc.sum_u2;
  L u_peak = acc.u_peak;
  LMask<W> ok = acc.ok;
  const L* __restrict in_d = io.d;
  const L* __restrict in_m = io.m;
  const L* __restrict in_r = io.r;
  L* __restrict out_e = io.e;
  L* __restrict out_u = io.u;
  LStatus<W>* __restrict out_st = io.st;
  for (std::int64_t i = 0; i < n; ++i) {
    const L q = g.plant.predicted_output();  // as sim::LtiPlant::output()
    const L measured = q + in_m[i];
    const L y = sensed ? g.sensor.measure(measured) : measured;  // (measure() is y without them)
    StepResult<L> r;
    if constexpr (K > 0) {
      r = g.ctrl.template step_fixed<K, true>(y - in_r[i]);
    } else {
      r = g.ctrl.step(y - in_r[i]);
    }
    L u = r.u;
    if (limited) u = lanes::select(u < lo, lo, lanes::select(hi < u, hi, u));  // std::clamp
    const L applied = u + in_d[i];
    for (int s = 0; s < substeps; ++s) g.plant.step(applied);
    const L e = q - in_r[i];
    out_e[i] = e;
    out_u[i] = u;
    out_st[i] = r.status;
    // sim::ClosedLoop::check (false for NaN), then sim::simulate's sum of u^2 and peak |u|
    // (std::max(peak, |u|); |u| as x < 0 ? -x : x, the same value wherever the check passes).
    const L au = lanes::abs(u);
    ok = ok & (lanes::abs(e) <= bound) & (au <= finite_max);
    sum_u2 = sum_u2 + u * u;
    u_peak = lanes::select(u_peak < au, au, u_peak);
  }
  acc.sum_u2 = sum_u2;
  acc.u_peak = u_peak;
  acc.ok = ok;
}

// Which loop of SMLC_BATCH_SMLC_LOOPS runs a group's block: its table window K = 1..8 when the
// controller runs the paper's plain law from the table, else 0 (step()).
template <int W>
int smlc_loop_index(const Smlc<W>& c) noexcept {
  static_assert(Smlc<W>::kUnrolledActive == 8, "SMLC_BATCH_SMLC_LOOPS has one loop per window");
  return c.plain_law() ? c.fixed_active() : 0;
}

}  // namespace smlc::batch::detail

// The loop compiled three times, one function per instruction set at its lane count
// (width_of): AVX-512 at 8 lanes, AVX2 at 4, baseline x86-64 at 2. run_batch picks one per
// batch (the best the machine has, or the one asked for: BatchSpec::isa, SMLC_BATCH_ISA), so
// that every version can be run, timed and compared on one machine. flatten: the kernel's
// blocks inlined into each version (else they would run their baseline code, and the AVX-512
// version would gain nothing).
// The sanitizer build checks memory and undefined behaviour, not the ISA paths (the Release
// build's tests run the three): there the loops are compiled once, at the baseline's 2 lanes,
// and not flattened, and every ISA runs that one. The same source with -ffp-contract=off gives
// the same bits either way; the three flattened versions of its nine SMLC loops made the dense
// lane-loop file alone take 382 s of CPU to compile under the sanitizers, the longest file of
// the test command.
// SMLC_BATCH_VERSIONS(MACRO, ARGS...) expands MACRO(W, ATTR, ARGS...) once per compiled version:
// W its lane count, ATTR its function attributes.
#if defined(SMLC_SANITIZE)
#define SMLC_BATCH_VERSIONS(MACRO, ...) MACRO(2, , __VA_ARGS__)
#else
#define SMLC_BATCH_VERSIONS(MACRO, ...)                              \
  MACRO(8, __attribute__((target("avx512f"), flatten)), __VA_ARGS__) \
  MACRO(4, __attribute__((target("avx2"), flatten)), __VA_ARGS__)    \
  MACRO(2, __attribute__((flatten)), __VA_ARGS__)
#endif

// The SMLC loops of a plant kind P at W lanes: advance<K> for K = 0..8, each a function of its
// own (one function holding all nine loops compiled them worse: 67 to 80 ns per 8-lane step
// against 53), and advance_block() taking the dispatch once per block.
#define SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, K)                                              \
  ATTR void NAME##_##K##_##W(Group<W, Smlc<W>, P<W>>& g, std::int64_t n, const BlockIo<W>& io, \
                             BlockAccount<W>& acc) noexcept {                                  \
    advance<K>(g, n, io, acc);                                                                 \
  }
#define SMLC_BATCH_SMLC_CASE(W, NAME, K) \
  case K:                                \
    return NAME##_##K##_##W(g, n, io, acc);
#define SMLC_BATCH_SMLC_LOOPS_AT(W, ATTR, NAME, P)                                     \
  namespace {                                                                          \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 0)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 1)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 2)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 3)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 4)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 5)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 6)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 7)                                            \
  SMLC_BATCH_SMLC_LOOP(W, ATTR, NAME, P, 8)                                            \
  }                                                                                    \
  void advance_block(Group<W, Smlc<W>, P<W>>& g, std::int64_t n, const BlockIo<W>& io, \
                     BlockAccount<W>& acc) noexcept {                                  \
    switch (smlc_loop_index(g.ctrl)) {                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 1)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 2)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 3)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 4)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 5)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 6)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 7)                                                 \
      SMLC_BATCH_SMLC_CASE(W, NAME, 8)                                                 \
      default:                                                                         \
        return NAME##_0_##W(g, n, io, acc);                                            \
    }                                                                                  \
  }
// Every compiled version of the SMLC loops of plant kind P (lane_loop_smlc_*.cpp).
#define SMLC_BATCH_SMLC_LOOPS(NAME, P) SMLC_BATCH_VERSIONS(SMLC_BATCH_SMLC_LOOPS_AT, NAME, P)
