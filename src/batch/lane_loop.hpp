#pragma once
// The batched engine's lane groups and their per-sample loop (private to src/batch/): the loop
// (lane_loop_body.hpp) is compiled once per instruction set, each at its own lane count (W): 8
// for AVX-512 (one zmm register per value), 4 for AVX2 (one ymm), 2 for baseline x86-64 (one
// xmm). One function per version and kind of group, picked per batch, in lane_loop_pid.cpp,
// lane_loop_smlc_modal.cpp and lane_loop_smlc_dense.cpp, one translation unit per kind of group
// (they compile in parallel), so that the set-up, grouping and recording of batch.cpp compile
// once, without the versions. Every type below is templated on W.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "smlc/batch/batch.hpp"
#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/modal_stepper.hpp"
#include "smlc/kernel/pid.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/sim/closed_loop.hpp"

namespace smlc::batch::detail {

// The instruction sets the loop is compiled for (the sanitizer build: the baseline only).
enum class Isa : int { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };

// The lane count each version runs: a value fills one register of its instruction set. Eight
// lanes on AVX2 (two ymm per value) spilled the group's state to the stack (about 1300 moves
// against 800 arithmetic instructions in the SMLC loop's body) and ran at 22.7 ns per
// simulation-sample, where four run at 7.5; SSE2 at eight lanes 20.6 ns, at two 10.9
// (the loop alone, the paper's VCM with SMLC, one run of each width in the same process).
constexpr int width_of(Isa isa) noexcept {
  return isa == Isa::kAvx512 ? 8 : isa == Isa::kAvx2 ? 4 : 2;
}
static_assert(width_of(Isa::kAvx512) == kLanes, "kLanes is the widest group");

template <int W>
using L = Lanes<double, W>;
template <int W>
using LMask = lanes::Mask<double, W>;
template <int W>
using LStatus = std::array<StepStatus, W>;
// The two steppers of sim::LtiPlant<16>, per lane: modal when every run of the group has a
// verified modal form (as sim::init_lti_plant decides for each run alone), else dense.
template <int W>
using DensePlant = DiscreteLtiStepper<L<W>, 16, 1, 1>;
template <int W>
using ModalPlant = ModalLtiStepper<L<W>, 8>;
template <int W>
using Pid = PidController<L<W>>;
template <int W>
using Smlc = SlidingModeLearningController<L<W>, 1>;

// The sensor of sim::ClosedLoop::measure, per lane.
template <int W>
struct Sensor {
  using L = detail::L<W>;
  double resolution_um = 0.0;
  double inv_resolution = 0.0;
  int delay = 0;
  int ring_pos = 0;
  std::array<L, sim::kMaxSensorDelaySamples + 1> ring{};

  L measure(L q_plus_noise) noexcept {
    L y = q_plus_noise;
    if (resolution_um > 0) {
      const L t = y * L(inv_resolution) + L(0.5);
      L f;
      for (int l = 0; l < W; ++l) f.set(l, std::floor(t[l]));
      y = L(resolution_um) * f;
    }
    if (delay == 0) return y;
    ring[static_cast<std::size_t>(ring_pos)] = y;
    int out = ring_pos - delay;
    if (out < 0) out += sim::kMaxSensorDelaySamples + 1;
    ring_pos = ring_pos == sim::kMaxSensorDelaySamples ? 0 : ring_pos + 1;
    return ring[static_cast<std::size_t>(out)];
  }
};

template <int W, class Ctrl, class Plant>
struct Group {
  Plant plant{};
  Ctrl ctrl{};
  Sensor<W> sensor{};
  double limit_a = 0.0;
  int substeps = 1;
};

// What the loop accumulates per lane over a block, for sim::simulate's accounting (the same
// operations in the same order per lane): sum of u^2 and peak |u| from the block's start
// values, and whether every tick passed sim::ClosedLoop::check (|e| <= bound, |u| finite).
// When a lane fails the check, the sums of that block are discarded and the per-lane path of
// batch.cpp recounts it from the start values.
template <int W>
struct BlockAccount {
  using L = detail::L<W>;
  L bound{std::numeric_limits<double>::max()};
  L sum_u2{};
  L u_peak{};
  LMask<W> ok{true};
};

template <int W>
struct BlockIo {
  using L = detail::L<W>;
  const L* d = nullptr;  // input disturbance
  const L* m = nullptr;  // measurement signal
  const L* r = nullptr;  // reference
  L* e = nullptr;        // true error
  L* u = nullptr;        // command after the actuator limit
  LStatus<W>* st = nullptr;
};

// Advances a lane group by n ticks (sim::ClosedLoop::tick, operation for operation, on W lanes),
// accumulating `acc`, with the loop of W's instruction set (width_of; the caller checked that
// the machine has it: run_batch's resolve_isa). Defined for W = 8, 4 and 2 (the sanitizer
// build: 2 only, compiled at the baseline).
#define SMLC_BATCH_DECLARE_BLOCKS(W)                                                            \
  void advance_block(Group<W, Pid<W>, DensePlant<W>>& g, std::int64_t n, const BlockIo<W>& io,  \
                     BlockAccount<W>& acc) noexcept;                                            \
  void advance_block(Group<W, Pid<W>, ModalPlant<W>>& g, std::int64_t n, const BlockIo<W>& io,  \
                     BlockAccount<W>& acc) noexcept;                                            \
  void advance_block(Group<W, Smlc<W>, DensePlant<W>>& g, std::int64_t n, const BlockIo<W>& io, \
                     BlockAccount<W>& acc) noexcept;                                            \
  void advance_block(Group<W, Smlc<W>, ModalPlant<W>>& g, std::int64_t n, const BlockIo<W>& io, \
                     BlockAccount<W>& acc) noexcept;
SMLC_BATCH_DECLARE_BLOCKS(8)
SMLC_BATCH_DECLARE_BLOCKS(4)
SMLC_BATCH_DECLARE_BLOCKS(2)
#undef SMLC_BATCH_DECLARE_BLOCKS

}  // namespace smlc::batch::detail
