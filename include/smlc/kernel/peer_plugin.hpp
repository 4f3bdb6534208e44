#pragma once
/// A peer learning block (the repetitive controller or the AFC, issue 14) plugged into an LTI
/// baseline chain at the learning plug-in's injection points (kernel/lti_controller.hpp's
/// LearningPlugin), so that rc*, afc* and smlc* plug-ins sit on the same loop the same way.
///
/// At sample k, with C the chain's block 0 and F its filters (blocks 1..):
///   w = the learner's output for the error e (RepetitiveController or
///       AdaptiveFeedforwardController: both step(e) -> w, learned from e itself)
///   kPlantInput:    u = F C(-e) - w          (w added after the whole chain)
///   kBeforeFilters: u = F (C(-e) - w)        (after block 0, through the filters)
/// w enters with the sign of the feedback C e, so that a positive learning gain learns: the map
/// from w to e is minus the lifted loop's map from w~ (the SMLC plug-in's input, added with a
/// plus sign) to e. Substeps hold e and w, as the SMLC plug-in does.
/// Non-finite e: the learner outputs w as learned without learning; the chain holds its
/// output (the command of the last finite sample), as the SMLC plug-in's safe path.
/// Real-time: step() and step_substep() are noexcept and allocation-free (the RC allocates its
/// memory in init(), the AFC nothing).
#include <span>
#include <utility>

#include "smlc/kernel/afc.hpp"
#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/lti_controller.hpp"
#include "smlc/kernel/repetitive.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc {

template <typename Learner, typename Scalar = double, int MaxBlocks = 8, int MaxStates = 16>
class PeerPlugin {
 public:
  using Chain = LtiChain<Scalar, MaxBlocks, MaxStates>;
  using Block = typename Chain::Block;

  /// The learner's configuration, the chain and where w enters. kBadOption: kBeforeFilters
  /// with a chain of one block. Otherwise as the learner's and the chain's init. On failure
  /// the plug-in is unchanged. Real-time: no.
  template <typename Config>
  InitStatus init(const Config& config, double sample_time_s, std::span<const Block> blocks,
                  int substeps, InjectionPoint where) noexcept {
    Chain chain;
    InitStatus st = chain.init(blocks, substeps);
    if (st != InitStatus::kOk) return st;
    const int split = where == InjectionPoint::kPlantInput ? chain.size() : 1;
    if (split > chain.size()) return InitStatus::kBadOption;
    Learner learner;
    st = learner.init(config, sample_time_s);
    if (st != InitStatus::kOk) return st;
    chain_ = chain;
    learner_ = std::move(learner);
    split_ = split;
    reset_hold();
    return InitStatus::kOk;
  }

  /// Substep 0 of a controller sample: e in um, u out in A; .w = the learner's w, .s = e.
  /// Real-time: yes.
  [[nodiscard]] StepResult<Scalar> step(Scalar error_um) noexcept {
    const Mask finite = lanes::is_finite(error_um);
    finite_ = finite;
    const StepResult<Scalar> r = learner_.step(error_um);
    if (lanes::none(finite)) return {u_hold_, error_um, r.w, r.status};
    e_hold_ = lanes::select(finite, -error_um, e_hold_);
    w_hold_ = lanes::select(finite, r.w, w_hold_);
    const Scalar pre = chain_.run(0, split_, 0, e_hold_, finite);
    u_hold_ = chain_.run(split_, chain_.size(), 0, pre - w_hold_, finite);
    return {u_hold_, error_um, r.w, r.status};
  }
  /// Substep j (1..substeps - 1), e and w held. Real-time: yes.
  [[nodiscard]] Scalar step_substep(int j) noexcept {
    if (lanes::none(finite_)) return u_hold_;
    const Scalar pre = chain_.run(0, split_, j, e_hold_, finite_);
    u_hold_ = chain_.run(split_, chain_.size(), j, pre - w_hold_, finite_);
    return u_hold_;
  }

  void reset() noexcept {
    learner_.reset();
    chain_.reset();
    reset_hold();
  }
  [[nodiscard]] int substeps() const noexcept { return chain_.substeps(); }
  [[nodiscard]] int injection_block() const noexcept { return split_; }
  [[nodiscard]] Learner& learner() noexcept { return learner_; }
  [[nodiscard]] const Learner& learner() const noexcept { return learner_; }
  [[nodiscard]] Chain& chain() noexcept { return chain_; }
  [[nodiscard]] const Chain& chain() const noexcept { return chain_; }

 private:
  using Mask = lanes::mask_t<Scalar>;
  void reset_hold() noexcept {
    u_hold_ = Scalar(0);
    e_hold_ = Scalar(0);
    w_hold_ = Scalar(0);
    finite_ = Mask(true);
  }
  Learner learner_{};
  Chain chain_{};
  int split_ = 0;  // the blocks before the injection point: [0, split_)
  Scalar u_hold_{}, e_hold_{}, w_hold_{};
  Mask finite_ = Mask(true);
};

/// The repetitive controller and the AFC on a chain, for one loop (double).
using RepetitivePeer = PeerPlugin<RepetitiveController<double>>;
using AfcPeer = PeerPlugin<AdaptiveFeedforwardController<double>>;

}  // namespace smlc
