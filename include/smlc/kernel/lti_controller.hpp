#pragma once
/// Feedback controllers as discrete LTI blocks: a PID, notches, lead-lag, any C(z).
///
///   LtiBlock      one SISO block  y[k] = C x[k] + D u[k],  x[k+1] = A x[k] + B u[k]
///                 (the output of a sample uses that sample's input: D feeds through, as a
///                 PD's does), at its own rate Ts/m (m = the rate divisor, 1 = the controller
///                 rate Ts).
///   LtiChain      blocks in series, each at its own rate, stepped per plant substep.
///   LtiController the feedback law u = -C(z) e of a chain C (e = y - q_d, DESIGN.md section 2:
///                 a C designed with positive gains, C = K (fs (1 - z^-1) + Lambda) for the
///                 paper's PD, is a negative feedback; u = C e in the sign-free
///                 shorthand).
///
/// Timing (docs/controller.md): the chain runs at the plant's rate Ts/S (S = the plant
/// substeps per controller sample). At substep j = 0..S-1 of a controller sample, block b with
/// rate divisor m_b steps when j is a multiple of S/m_b (m_b divides S) and otherwise holds its
/// last output (ZOH); a block at m_b = 1 steps at j = 0 only. The harness calls step(e) at j = 0
/// (the measurement e of the sample) and step_substep(j) for j = 1..S-1 (e held), and applies
/// each returned u over its substep. With S = 1 this is one step per sample.
///
/// Arithmetic: each block is a DiscreteLtiStepper (its fixed summation order; same bits per
/// build for every Scalar, lanes included). A non-finite input (a sensor dropout, NaN) holds
/// the chain's output and leaves every state untouched (per lane for Lanes); the status says
/// kNonFiniteInput. No actuator limit here: the harness's actuator clamps u.
///
/// init() copies coefficients (no heap); step() is noexcept, allocation-free, O(sum n_b^2).
#include <array>
#include <cstdint>
#include <span>

#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/simd_lanes.hpp"
#include "smlc/kernel/smlc.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc {

/// Largest rate divisor of a block (a block at Ts/64); the plant substeps bound it in practice.
inline constexpr int kMaxRateDivisor = 64;

/// A matrix view over row-major storage, for init() without Eigen (firmware).
struct RowMajorView {
  const double* data = nullptr;
  int r = 0, c = 0;
  [[nodiscard]] int rows() const noexcept { return r; }
  [[nodiscard]] int cols() const noexcept { return c; }
  [[nodiscard]] double operator()(int i, int j) const noexcept { return data[i * c + j]; }
};

template <typename Scalar = double, int MaxStates = 16>
class LtiBlock {
 public:
  /// Copies a SISO discrete system (A n x n, B n x 1, C 1 x n, D 1 x 1; Eigen matrices or any
  /// type with rows(), cols(), operator()(i, j)). kBadOption when the shapes are wrong or n >
  /// MaxStates; kBadGain when an entry is not finite; kBadSampleTime when rate_divisor is not in
  /// 1..kMaxRateDivisor. On failure the block is unchanged. Real-time: no (O(n^2) copy).
  template <typename MatA, typename MatB, typename MatC, typename MatD>
  InitStatus init(const MatA& a, const MatB& b, const MatC& c, const MatD& d,
                  int rate_divisor = 1) noexcept {
    if (rate_divisor < 1 || rate_divisor > kMaxRateDivisor) return InitStatus::kBadSampleTime;
    if (b.cols() != 1 || c.rows() != 1 || d.rows() != 1 || d.cols() != 1) {
      return InitStatus::kBadOption;
    }
    const auto finite = [](const auto& m) {
      for (int i = 0; i < static_cast<int>(m.rows()); ++i) {
        for (int j = 0; j < static_cast<int>(m.cols()); ++j) {
          if (!lanes::is_finite(static_cast<double>(m(i, j)))) return false;
        }
      }
      return true;
    };
    if (!finite(a) || !finite(b) || !finite(c) || !finite(d)) return InitStatus::kBadGain;
    Stepper s;
    if (!s.init(a, b, c, d)) return InitStatus::kBadOption;
    stepper_ = s;
    divisor_ = rate_divisor;
    y_hold_ = Scalar(0);
    return InitStatus::kOk;
  }

  /// A transfer function num(z)/den(z), coefficients highest power first (den[0] != 0,
  /// num.size() <= den.size(): proper), realised in controllable canonical form. Real-time: no.
  InitStatus init_tf(std::span<const double> num, std::span<const double> den,
                     int rate_divisor = 1) noexcept {
    const int n = static_cast<int>(den.size()) - 1;
    if (n < 0 || num.empty() || num.size() > den.size() || n > MaxStates) {
      return InitStatus::kBadOption;
    }
    if (!(den[0] != 0) || !lanes::is_finite(den[0])) return InitStatus::kBadGain;
    // b padded to n + 1 (highest power first), both normalised by den[0].
    std::array<double, MaxStates + 1> bn{}, an{};
    const std::size_t pad = den.size() - num.size();
    for (std::size_t i = 0; i < num.size(); ++i) bn[pad + i] = num[i] / den[0];
    for (int i = 0; i <= n; ++i) an[static_cast<std::size_t>(i)] = den[i] / den[0];
    std::array<double, MaxStates * MaxStates> a{};
    std::array<double, MaxStates> b{}, c{};
    for (int j = 0; j < n; ++j) a[j] = -an[static_cast<std::size_t>(j + 1)];
    for (int i = 1; i < n; ++i) a[i * n + (i - 1)] = 1.0;
    if (n > 0) b[0] = 1.0;
    for (int i = 0; i < n; ++i) {
      c[i] = bn[static_cast<std::size_t>(i + 1)] - an[static_cast<std::size_t>(i + 1)] * bn[0];
    }
    const double d = bn[0];
    return init(RowMajorView{a.data(), n, n}, RowMajorView{b.data(), n, 1},
                RowMajorView{c.data(), 1, n}, RowMajorView{&d, 1, 1}, rate_divisor);
  }

  /// One sample: returns y[k] = C x[k] + D u[k] and advances x. Real-time: yes.
  Scalar step(Scalar u) noexcept {
    y_hold_ = stepper_.output(0, &u);
    stepper_.step(&u);
    return y_hold_;
  }
  /// The lanes in `take` step; the others keep their state and output. Real-time: yes.
  Scalar step(Scalar u, lanes::mask_t<Scalar> take) noexcept {
    if (lanes::all(take)) return step(u);
    const std::array<Scalar, MaxStates> saved = stepper_.state();
    const Scalar y_old = y_hold_;
    const Scalar y = step(u);
    std::array<Scalar, MaxStates>& x = stepper_.state();
    for (int i = 0; i < stepper_.states(); ++i) x[i] = lanes::select(take, x[i], saved[i]);
    y_hold_ = lanes::select(take, y, y_old);
    return y_hold_;
  }
  /// The output of the last step (held between the block's own samples).
  [[nodiscard]] Scalar held_output() const noexcept { return y_hold_; }

  void reset() noexcept {
    stepper_.reset();
    y_hold_ = Scalar(0);
  }
  [[nodiscard]] int rate_divisor() const noexcept { return divisor_; }
  [[nodiscard]] int states() const noexcept { return stepper_.states(); }
  /// The state x, for save / restore (write access: the block's next step starts from it).
  [[nodiscard]] std::array<Scalar, MaxStates>& state() noexcept { return stepper_.state(); }
  [[nodiscard]] const std::array<Scalar, MaxStates>& state() const noexcept {
    return stepper_.state();
  }

 private:
  using Stepper = DiscreteLtiStepper<Scalar, MaxStates, 1, 1>;
  Stepper stepper_{};
  int divisor_ = 1;
  Scalar y_hold_{};
};

/// Blocks in series (block 0 first), each at its own rate (header comment). An empty chain is
/// the identity. Real-time: step() and step_substep() are noexcept and allocation-free.
template <typename Scalar = double, int MaxBlocks = 8, int MaxStates = 16>
class LtiChain {
 public:
  using Block = LtiBlock<Scalar, MaxStates>;
  using Mask = lanes::mask_t<Scalar>;

  /// Takes the blocks (initialised) and the plant substeps S per controller sample. Returns
  /// kBadOption when there are more than MaxBlocks blocks, kBadSampleTime when a block's rate
  /// divisor does not divide S. Real-time: no.
  InitStatus init(std::span<const Block> blocks, int substeps = 1) noexcept {
    if (blocks.size() > static_cast<std::size_t>(MaxBlocks)) return InitStatus::kBadOption;
    if (substeps < 1) return InitStatus::kBadSampleTime;
    for (const Block& b : blocks) {
      if (substeps % b.rate_divisor() != 0) return InitStatus::kBadSampleTime;
    }
    count_ = static_cast<int>(blocks.size());
    substeps_ = substeps;
    for (int i = 0; i < count_; ++i) {
      blocks_[i] = blocks[static_cast<std::size_t>(i)];
      every_[i] = substeps / blocks_[i].rate_divisor();
    }
    reset();
    return InitStatus::kOk;
  }

  /// Runs blocks [first, last) at substep j on the input x (the input of block `first`),
  /// for the lanes in `take`; returns the output of block last - 1 (x when first == last).
  /// A block that does not step at j passes its held output on. Real-time: yes.
  Scalar run(int first, int last, int j, Scalar x, Mask take = Mask(true)) noexcept {
    for (int b = first; b < last; ++b) {
      x = j % every_[b] == 0 ? blocks_[b].step(x, take) : blocks_[b].held_output();
    }
    return x;
  }
  /// The whole chain at substep j. Real-time: yes.
  Scalar step(Scalar x, int j = 0, Mask take = Mask(true)) noexcept {
    return run(0, count_, j, x, take);
  }

  void reset() noexcept {
    for (int i = 0; i < count_; ++i) blocks_[i].reset();
  }
  [[nodiscard]] int size() const noexcept { return count_; }
  [[nodiscard]] int substeps() const noexcept { return substeps_; }
  [[nodiscard]] Block& block(int i) noexcept { return blocks_[i]; }
  [[nodiscard]] const Block& block(int i) const noexcept { return blocks_[i]; }

 private:
  std::array<Block, MaxBlocks> blocks_{};
  std::array<int, MaxBlocks> every_{};  // block b steps at substeps j with j % every_[b] == 0
  int count_ = 0;
  int substeps_ = 1;
};

/// The feedback law u = -C(z) e of a chain C, for the closed-loop harness (header comment).
/// Real-time: step() and step_substep() are noexcept and allocation-free.
template <typename Scalar = double, int MaxBlocks = 8, int MaxStates = 16>
class LtiController {
 public:
  using Chain = LtiChain<Scalar, MaxBlocks, MaxStates>;
  using Block = typename Chain::Block;

  /// See LtiChain::init. Real-time: no.
  InitStatus init(std::span<const Block> blocks, int substeps = 1) noexcept {
    const InitStatus st = chain_.init(blocks, substeps);
    if (st == InitStatus::kOk) reset();
    return st;
  }

  /// Substep 0 of a controller sample: the measurement error e (um), u out (A). s reports
  /// C(z) e (= -u), w is 0. Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const Mask finite = lanes::is_finite(error_um);
    finite_ = finite;  // the substeps of this sample hold too
    if (lanes::none(finite)) return {u_hold_, -u_hold_, Scalar(0), status(finite)};
    e_hold_ = lanes::select(finite, -error_um, e_hold_);
    u_hold_ = chain_.step(e_hold_, 0, finite);
    return {u_hold_, -u_hold_, Scalar(0), status(finite)};
  }
  /// Substep j (1..substeps - 1) of the same sample, e held: the u of that substep (A).
  /// Real-time: yes.
  [[nodiscard]] Scalar step_substep(int j) noexcept {
    if (lanes::none(finite_)) return u_hold_;
    u_hold_ = chain_.step(e_hold_, j, finite_);
    return u_hold_;
  }

  void reset() noexcept {
    chain_.reset();
    u_hold_ = Scalar(0);
    e_hold_ = Scalar(0);
    finite_ = Mask(true);
  }
  [[nodiscard]] int substeps() const noexcept { return chain_.substeps(); }
  [[nodiscard]] Chain& chain() noexcept { return chain_; }
  [[nodiscard]] const Chain& chain() const noexcept { return chain_; }
  /// The output held since the last step (what a non-finite measurement gets), and the error
  /// held for the substeps: with the blocks' states all there is to save at a sample boundary
  /// (every block steps at substep 0, so their held outputs are rewritten before use).
  [[nodiscard]] Scalar held_output() const noexcept { return u_hold_; }
  [[nodiscard]] Scalar held_error() const noexcept { return e_hold_; }
  /// Restores held_output() and held_error() (a saved state). Real-time: yes.
  void set_holds(Scalar u_hold, Scalar e_hold) noexcept {
    u_hold_ = u_hold;
    e_hold_ = e_hold;
  }

 private:
  using Mask = lanes::mask_t<Scalar>;
  static lanes::status_t<Scalar> status(Mask finite) noexcept {
    return lanes::make_status(finite, Mask(false));
  }
  Chain chain_{};
  Scalar u_hold_{}, e_hold_{};
  Mask finite_ = Mask(true);
};

/// Where the learned feedforward enters a plug-in loop.
enum class InjectionPoint : std::uint8_t {
  kPlantInput = 0,     ///< u = F C(-e) + (w~ - Q sgn s): added after the whole chain
  kBeforeFilters = 1,  ///< u = F (C(-e) + w~ - Q sgn s): after block 0, through blocks 1..
};
/// What drives the learning of a plug-in.
enum class LearningSignal : std::uint8_t {
  kSurface = 0,   ///< s = de/dt + Lambda e + Gamma int e (Eq. 8, the SMLC's own surface)
  kFeedback = 1,  ///< s = the output of the blocks before the injection point for the input e
};

/// The learning controller as a plug-in on any LTI feedback loop (issue 12 item 4):
///   u = -F(z) C(z) e + (w~ - Q sgn(s))   injected at the plant input, or
///   u = F(z) (w~ - Q sgn(s) - C(z) e)    injected before the filters F (blocks 1.. of the chain,
///                                        C = block 0),
/// with w~ and its learning those of SlidingModeLearningController (Eq. 11-13), driven by s:
/// its own sliding variable (kSurface), or the part of the chain before the injection point
/// applied to e (kFeedback: s = C e; with C = K (d/dt + Lambda + Gamma/s) that is K times
/// Eq. (8)'s s). The SMLC runs with K = 0 (its -K s is the chain's job); for kFeedback its
/// surface is set to the identity (Lambda = 1, no derivative, no integral), so it learns from s
/// exactly as given. w~ is computed once per controller sample and held over the substeps.
/// With an empty chain and kSurface this is the SMLC itself with K = 0.
/// Real-time: step() and step_substep() are noexcept and allocation-free.
template <typename Scalar = double, int MaxBlocks = 8, int MaxStates = 16>
class LearningPlugin {
 public:
  using Chain = LtiChain<Scalar, MaxBlocks, MaxStates>;
  using Block = typename Chain::Block;

  /// The learning part (config.K is ignored: set to 0), the chain and where w~ enters.
  /// kBadOption: kBeforeFilters with an empty chain, or kFeedback with a block before the
  /// injection point that does not run at the controller rate. Otherwise as the SMLC's and the
  /// chain's init. Real-time: no (the SMLC allocates its tables).
  InitStatus init(const SmlcConfig& config, double sample_time_s, std::span<const Block> blocks,
                  int substeps, InjectionPoint where, LearningSignal learn) noexcept {
    Chain chain;
    InitStatus st = chain.init(blocks, substeps);
    if (st != InitStatus::kOk) return st;
    const int split = where == InjectionPoint::kPlantInput ? chain.size() : 1;
    if (split > chain.size()) return InitStatus::kBadOption;
    if (learn == LearningSignal::kFeedback) {
      for (int b = 0; b < split; ++b) {
        if (chain.block(b).rate_divisor() != 1) return InitStatus::kBadOption;
      }
    }
    SmlcConfig c = config;
    c.K = 0.0;
    if (learn == LearningSignal::kFeedback) {
      c.Lambda = 1.0;
      c.Gamma = 0.0;
    }
    st = smlc_.init(c, sample_time_s);
    if (st != InitStatus::kOk) return st;
    chain_ = chain;
    split_ = split;
    learn_ = learn;
    if (learn == LearningSignal::kFeedback) {
      // s = the input itself: no derivative ((e - e_prev) * 0 = 0), Gamma = 0 (set above).
      for (int lane = 0; lane < lanes::width_v<Scalar>; ++lane) {
        lanes::set_lane(smlc_.surface().fs, lane, 0.0);
      }
    }
    reset_hold();
    return InitStatus::kOk;
  }

  /// Substep 0 of a controller sample: e in um, u out in A; s and w~ of the learning part.
  /// Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const Mask finite = lanes::is_finite(error_um);
    finite_ = finite;  // the substeps of this sample hold too
    if (lanes::none(finite)) {
      // The SMLC's safe path: w~ at the current phase, its state frozen; the chain holds.
      const StepResult<Scalar> r = smlc_.step(error_um);
      return {u_hold_, r.s, r.w, r.status};
    }
    e_hold_ = lanes::select(finite, -error_um, e_hold_);
    StepResult<Scalar> r;
    Scalar pre;
    if (learn_ == LearningSignal::kSurface) {
      r = smlc_.step(error_um);
      pre = chain_.run(0, split_, 0, e_hold_, finite);
    } else {
      pre = chain_.run(0, split_, 0, e_hold_, finite);
      // A lane with a non-finite e keeps it (the SMLC's safe path, its state frozen there).
      r = smlc_.step(lanes::select(finite, -pre, error_um));
    }
    ff_hold_ = lanes::select(finite, r.u, ff_hold_);
    u_hold_ = chain_.run(split_, chain_.size(), 0, pre + ff_hold_, finite);
    return {u_hold_, r.s, r.w, r.status};
  }
  /// Substep j (1..substeps - 1), e and w~ held. Real-time: yes.
  [[nodiscard]] Scalar step_substep(int j) noexcept {
    if (lanes::none(finite_)) return u_hold_;
    const Scalar pre = chain_.run(0, split_, j, e_hold_, finite_);
    u_hold_ = chain_.run(split_, chain_.size(), j, pre + ff_hold_, finite_);
    return u_hold_;
  }

  void reset() noexcept {
    smlc_.reset();
    chain_.reset();
    reset_hold();
  }
  /// Tells the learning part a new period (SlidingModeLearningController::change_period).
  bool change_period(double period_s) noexcept { return smlc_.change_period(period_s); }

  [[nodiscard]] int substeps() const noexcept { return chain_.substeps(); }
  [[nodiscard]] int injection_block() const noexcept { return split_; }
  [[nodiscard]] LearningSignal learning_signal() const noexcept { return learn_; }
  [[nodiscard]] SlidingModeLearningController<Scalar, 1>& learner() noexcept { return smlc_; }
  [[nodiscard]] const SlidingModeLearningController<Scalar, 1>& learner() const noexcept {
    return smlc_;
  }
  [[nodiscard]] Chain& chain() noexcept { return chain_; }
  [[nodiscard]] const Chain& chain() const noexcept { return chain_; }

 private:
  using Mask = lanes::mask_t<Scalar>;
  void reset_hold() noexcept {
    u_hold_ = Scalar(0);
    e_hold_ = Scalar(0);
    ff_hold_ = Scalar(0);
    finite_ = Mask(true);
  }
  SlidingModeLearningController<Scalar, 1> smlc_{};
  Chain chain_{};
  int split_ = 0;  // the blocks before the injection point: [0, split_)
  LearningSignal learn_ = LearningSignal::kSurface;
  Scalar u_hold_{}, e_hold_{}, ff_hold_{};
  Mask finite_ = Mask(true);
};

}  // namespace smlc
