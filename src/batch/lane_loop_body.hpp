#pragma once
// The batched engine's per-sample loop (included by the lane_loop_*.cpp files, one per kind of
// lane group, so that each compiles on its own: the clones of the SMLC loop are what GCC takes
// longest over). Private to src/batch/.
#include "lane_loop.hpp"

namespace smlc::batch::detail {

// sim::ClosedLoop::tick, operation for operation, on W lanes. K > 0 (SMLC only): the
// controller's step_fixed<K, plain law>(), its dispatch taken once for the block by
// advance_any() (the same code as step(), so the same bits); K = 0: step().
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
  for (std::int64_t i = 0; i < n; ++i) {
    const L q = g.plant.predicted_output();  // as sim::LtiPlant::output()
    const L measured = q + io.m[i];
    const L y = sensed ? g.sensor.measure(measured) : measured;  // (measure() is y without them)
    StepResult<L> r;
    if constexpr (K > 0) {
      r = g.ctrl.template step_fixed<K, true>(y - io.r[i]);
    } else {
      r = g.ctrl.step(y - io.r[i]);
    }
    L u = r.u;
    if (limited) u = lanes::select(u < lo, lo, lanes::select(hi < u, hi, u));  // std::clamp
    const L applied = u + io.d[i];
    for (int s = 0; s < substeps; ++s) g.plant.step(applied);
    const L e = q - io.r[i];
    io.e[i] = e;
    io.u[i] = u;
    io.st[i] = r.status;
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

// advance() with the SMLC's active-count dispatch taken once for the block: one loop per
// table window of the paper's plain law (K = 1..8), step() for the rest (options, closed form).
template <class Plant>
inline void advance_any(Group<Smlc, Plant>& g, std::int64_t n, const BlockIo& io,
                        BlockAccount& acc) noexcept {
  static_assert(Smlc::kUnrolledActive == 8, "one case per table window below");
  switch (g.ctrl.plain_law() ? g.ctrl.fixed_active() : 0) {
    case 1:
      return advance<1>(g, n, io, acc);
    case 2:
      return advance<2>(g, n, io, acc);
    case 3:
      return advance<3>(g, n, io, acc);
    case 4:
      return advance<4>(g, n, io, acc);
    case 5:
      return advance<5>(g, n, io, acc);
    case 6:
      return advance<6>(g, n, io, acc);
    case 7:
      return advance<7>(g, n, io, acc);
    case 8:
      return advance<8>(g, n, io, acc);
    default:
      return advance<0>(g, n, io, acc);
  }
}

}  // namespace smlc::batch::detail

// The loop compiled three times; the loader picks the best for the machine (ifunc). flatten:
// the kernel's blocks inlined into each clone (else they would run their baseline code, and
// the AVX-512 clone would gain nothing).
#define SMLC_BATCH_CLONES __attribute__((target_clones("avx512f", "avx2", "default"), flatten))
