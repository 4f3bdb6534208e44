#pragma once
// The batched engine's per-sample loop (included by the lane_loop_*.cpp files, one per kind of
// lane group, so that each compiles on its own: the clones of the SMLC loop are what GCC takes
// longest over). Private to src/batch/.
#include "lane_loop.hpp"

namespace smlc::batch::detail {

// sim::ClosedLoop::tick, operation for operation, on W lanes.
template <class Ctrl, class Plant>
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
    const StepResult<L> r = g.ctrl.step(y - io.r[i]);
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

}  // namespace smlc::batch::detail

// The loop compiled three times; the loader picks the best for the machine (ifunc). flatten:
// the kernel's blocks inlined into each clone (else they would run their baseline code, and
// the AVX-512 clone would gain nothing).
#define SMLC_BATCH_CLONES __attribute__((target_clones("avx512f", "avx2", "default"), flatten))
