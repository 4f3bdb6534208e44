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
template <int K, class Ctrl, class Plant>
inline void advance(Group<Ctrl, Plant>& g, std::int64_t n, const BlockIo& io,
                    BlockAccount& acc) noexcept {
  const L hi(g.limit_a);
  const L lo(-g.limit_a);
  const bool limited = g.limit_a > 0;
  const bool sensed = g.sensor.resolution_um > 0 || g.sensor.delay > 0;
  const int substeps = g.substeps;
  const L bound = acc.bound;
  const L finite_max(std::numeric_limits<double>::max());
  L sum_u2 = acc.sum_u2;
  L u_peak = acc.u_peak;
  LMask ok = acc.ok;
  const L* __restrict in_d = io.d;
  const L* __restrict in_m = io.m;
  const L* __restrict in_r = io.r;
  L* __restrict out_e = io.e;
  L* __restrict out_u = io.u;
  LStatus* __restrict out_st = io.st;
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
inline int smlc_loop_index(const Smlc& c) noexcept {
  static_assert(Smlc::kUnrolledActive == 8, "SMLC_BATCH_SMLC_LOOPS has one loop per window");
  return c.plain_law() ? c.fixed_active() : 0;
}

}  // namespace smlc::batch::detail

// The loop compiled three times, one function per instruction set: AVX-512, AVX2 and baseline
// x86-64. run_batch picks one per batch (the best the machine has, or the one asked for:
// BatchSpec::isa, SMLC_BATCH_ISA), so that every version can be run, timed and compared on
// one machine. flatten: the kernel's blocks inlined into each version (else they would run
// their baseline code, and the AVX-512 version would gain nothing).
// The sanitizer build checks memory and undefined behaviour, not the ISA paths (the Release
// build's tests run the three): there the loops are compiled once, at the baseline, and not
// flattened, and every ISA runs that one. The same source with -ffp-contract=off gives the same
// bits either way; the three flattened versions of its nine SMLC loops made the dense lane-loop
// file alone take 382 s of CPU to compile under the sanitizers, the longest file of the test
// command.
// SMLC_BATCH_VERSIONS(NAME, PARAMS, BODY) defines NAME_avx512, NAME_avx2 and NAME_base
// (sanitizer build: NAME_base only); SMLC_BATCH_PICK(NAME, isa, ARGS) calls the one for isa.
#if defined(SMLC_SANITIZE)
#define SMLC_BATCH_VERSIONS(NAME, PARAMS, BODY) \
  void NAME##_base PARAMS noexcept { BODY; }
#define SMLC_BATCH_PICK(NAME, isa, ARGS) ((void)(isa), NAME##_base ARGS)
#else
#define SMLC_BATCH_VERSIONS(NAME, PARAMS, BODY)                                            \
  __attribute__((target("avx512f"), flatten)) void NAME##_avx512 PARAMS noexcept { BODY; } \
  __attribute__((target("avx2"), flatten)) void NAME##_avx2 PARAMS noexcept { BODY; }      \
  __attribute__((flatten)) void NAME##_base PARAMS noexcept { BODY; }
#define SMLC_BATCH_PICK(NAME, isa, ARGS)                             \
  ((isa) == ::smlc::batch::detail::Isa::kAvx512 ? NAME##_avx512 ARGS \
   : (isa) == ::smlc::batch::detail::Isa::kAvx2 ? NAME##_avx2 ARGS   \
                                                : NAME##_base ARGS)
#endif

// The SMLC loops of a plant kind P: advance<K> for K = 0..8, each a function of its own with
// its versions (one function holding all nine loops compiled them worse: 67 to 80 ns per 8-lane
// step against 53), and advance_block() taking the dispatch once per block.
#define SMLC_BATCH_SMLC_LOOP(NAME, P, K)                                                          \
  SMLC_BATCH_VERSIONS(NAME##_##K,                                                                 \
                      (Group<Smlc, P> & g, std::int64_t n, const BlockIo& io, BlockAccount& acc), \
                      advance<K>(g, n, io, acc))
#define SMLC_BATCH_SMLC_CASE(NAME, K) \
  case K:                             \
    return SMLC_BATCH_PICK(NAME##_##K, isa, (g, n, io, acc));
#define SMLC_BATCH_SMLC_LOOPS(NAME, P)                                                        \
  namespace {                                                                                 \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 0)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 1)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 2)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 3)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 4)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 5)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 6)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 7)                                                            \
  SMLC_BATCH_SMLC_LOOP(NAME, P, 8)                                                            \
  }                                                                                           \
  void advance_block(Group<Smlc, P>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc, \
                     Isa isa) noexcept {                                                      \
    switch (smlc_loop_index(g.ctrl)) {                                                        \
      SMLC_BATCH_SMLC_CASE(NAME, 1)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 2)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 3)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 4)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 5)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 6)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 7)                                                           \
      SMLC_BATCH_SMLC_CASE(NAME, 8)                                                           \
      default:                                                                                \
        return SMLC_BATCH_PICK(NAME##_0, isa, (g, n, io, acc));                               \
    }                                                                                         \
  }
