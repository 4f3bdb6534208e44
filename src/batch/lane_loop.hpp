#pragma once
// The batched engine's lane groups and their per-sample loop (private to src/batch/): the loop
// (lane_loop_body.hpp) is compiled for AVX-512, AVX2 and baseline x86-64 (one function per
// version, picked per batch) in lane_loop_pid.cpp, lane_loop_smlc_modal.cpp and
// lane_loop_smlc_dense.cpp, one translation unit per kind of group (they compile in parallel),
// so that the set-up, grouping and recording of batch.cpp compile once, without the versions.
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

constexpr int W = kLanes;
using L = Lanes<double, W>;
using LMask = lanes::Mask<double, W>;
using LStatus = std::array<StepStatus, W>;
// The two steppers of sim::LtiPlant<16>, per lane: modal when every run of the group has a
// verified modal form (as sim::init_lti_plant decides for each run alone), else dense.
using DensePlant = DiscreteLtiStepper<L, 16, 1, 1>;
using ModalPlant = ModalLtiStepper<L, 8>;
using Pid = PidController<L>;
using Smlc = SlidingModeLearningController<L, 1>;

// The sensor of sim::ClosedLoop::measure, per lane.
struct Sensor {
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

template <class Ctrl, class Plant>
struct Group {
  Plant plant{};
  Ctrl ctrl{};
  Sensor sensor{};
  double limit_a = 0.0;
  int substeps = 1;
};

// What the loop accumulates per lane over a block, for sim::simulate's accounting (the same
// operations in the same order per lane): sum of u^2 and peak |u| from the block's start
// values, and whether every tick passed sim::ClosedLoop::check (|e| <= bound, |u| finite).
// When a lane fails the check, the sums of that block are discarded and the per-lane path of
// batch.cpp recounts it from the start values.
struct BlockAccount {
  L bound{std::numeric_limits<double>::max()};
  L sum_u2{};
  L u_peak{};
  LMask ok{true};
};

struct BlockIo {
  const L* d = nullptr;  // input disturbance
  const L* m = nullptr;  // measurement signal
  const L* r = nullptr;  // reference
  L* e = nullptr;        // true error
  L* u = nullptr;        // command after the actuator limit
  LStatus* st = nullptr;
};

// The instruction sets the loop is compiled for (the sanitizer build: the baseline only).
enum class Isa : int { kBaseline = 0, kAvx2 = 1, kAvx512 = 2 };

// Advances a lane group by n ticks (sim::ClosedLoop::tick, operation for operation, on W lanes),
// accumulating `acc`, with the loop compiled for `isa` (the caller checked that the machine
// has it: run_batch's resolve_isa).
void advance_block(Group<Pid, DensePlant>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc,
                   Isa isa) noexcept;
void advance_block(Group<Pid, ModalPlant>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc,
                   Isa isa) noexcept;
void advance_block(Group<Smlc, DensePlant>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc,
                   Isa isa) noexcept;
void advance_block(Group<Smlc, ModalPlant>& g, std::int64_t n, const BlockIo& io, BlockAccount& acc,
                   Isa isa) noexcept;

}  // namespace smlc::batch::detail
