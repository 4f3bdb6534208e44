#pragma once
/// A SISO discrete LTI system in block-diagonal (modal) form, for the inner loop of a
/// simulation: z[k+1] = Am z[k] + Bm u[k], with Am made of 2 x 2 blocks, and the next output
/// predicted as q[k+1] = Pm z[k] + (C B) u[k] (Pm = Cm Am). The same system as the dense
/// DiscreteLtiStepper in the coordinates z = V^-1 x: a 9-state plant costs about 60 products and
/// sums per sample instead of about 190, so the loop is no longer bound by the plant's arithmetic.
/// smlc::modal_form() (smlc/lti/modal.hpp) finds the blocks at setup (real Schur form, then
/// decoupling by Sylvester equations) and checks the result against the dense realisation.
///
/// Every block is 2 x 2: a complex pole pair, a defective pair (the rigid body's double pole
/// at 1), or two real poles side by side with zero coupling; an odd state count leaves one
/// padding state whose coefficients are all zero (it stays 0).
///
/// Summation order (the definition, the same for every Scalar, so a SIMD-lane stepper gives the
/// bits of W scalar ones): per block b,
///   z0' = (a00 z0 + a01 z1) + b0 u,   z1' = (a10 z0 + a11 z1) + b1 u,
///   r_b = p0 z0 + p1 z1 (the prediction's term of block b, from the old z);
/// then q[k+1] = tree_b(r_b) + cb u, tree_b the pairwise tree of lti_stepper.hpp over the blocks
/// in order; output() = tree_b(c0 z0 + c1 z1). Only cb u of q[k+1] waits for u[k].
/// Real-time: step() and the output queries are noexcept, allocation-free, constant time.
#include <array>

#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/lti_stepper.hpp"
#include "smlc/kernel/simd_lanes.hpp"

namespace smlc {

/// The coefficients of a modal realisation with up to MaxBlocks 2 x 2 blocks (2 MaxBlocks
/// states), as smlc::modal_form() computes them, with the change of coordinates x = V z.
template <int MaxBlocks = 8>
struct ModalForm {
  static constexpr int kMaxStates = 2 * MaxBlocks;
  int states = 0;  ///< n, the states of the original realisation
  int blocks = 0;  ///< ceil(n / 2)
  // Per block b: the block [[a00, a01], [a10, a11]], the input column (b0, b1), the output row
  // (c0, c1) and the prediction row (p0, p1) = (c0, c1) [[a00, a01], [a10, a11]].
  std::array<double, MaxBlocks> a00{}, a01{}, a10{}, a11{}, b0{}, b1{}, c0{}, c1{}, p0{}, p1{};
  double cb = 0.0;  ///< C B, the input term of the prediction
  /// x = V z: v[i][2 b + s] is state i's weight of modal state s of block b; z = Vinv x.
  std::array<std::array<double, kMaxStates>, kMaxStates> v{}, v_inv{};
};

template <typename Scalar = double, int MaxBlocks = 8>
class ModalLtiStepper {
 public:
  using Form = ModalForm<MaxBlocks>;

  /// Copies the coefficients of `f` into lane `lane` (Scalar = double: lane 0) and zeroes the
  /// state. Every lane must be given a form with the same block count (the first call sets it;
  /// a later lane with another count is refused). Returns false when the form is empty, too
  /// large or its block count differs. Real-time: no.
  bool set_lane(const Form& f, int lane = 0) noexcept {
    if (f.blocks < 1 || f.blocks > MaxBlocks) return false;
    if (lane > 0 && f.blocks != nb_) return false;
    nb_ = f.blocks;
    for (int b = 0; b < MaxBlocks; ++b) {
      lanes::set_lane(a00_[b], lane, f.a00[b]);
      lanes::set_lane(a01_[b], lane, f.a01[b]);
      lanes::set_lane(a10_[b], lane, f.a10[b]);
      lanes::set_lane(a11_[b], lane, f.a11[b]);
      lanes::set_lane(b0_[b], lane, f.b0[b]);
      lanes::set_lane(b1_[b], lane, f.b1[b]);
      lanes::set_lane(c0_[b], lane, f.c0[b]);
      lanes::set_lane(c1_[b], lane, f.c1[b]);
      lanes::set_lane(p0_[b], lane, f.p0[b]);
      lanes::set_lane(p1_[b], lane, f.p1[b]);
    }
    lanes::set_lane(cb_, lane, f.cb);
    reset();
    return true;
  }

  void reset() noexcept {
    z0_.fill(Scalar(0));
    z1_.fill(Scalar(0));
    predicted_ = false;
  }

  /// C x of the current state (the tree order of the header).
  [[nodiscard]] Scalar output() const noexcept {
    return dispatch([&]<int NB>() {
      return detail::lti_tree_sum<0, NB>([&](int b) { return c0_[b] * z0_[b] + c1_[b] * z1_[b]; });
    });
  }

  /// The prediction made by the last step(), or output() when the state was set since.
  [[nodiscard]] Scalar predicted_output() const noexcept { return predicted_ ? y_next_ : output(); }

  /// z <- Am z + Bm u, and the prediction of the next output.
  void step(Scalar u) noexcept {
    dispatch([&]<int NB>() {
      step_n<NB>(u);
      return 0;
    });
  }

  [[nodiscard]] int blocks() const noexcept { return nb_; }
  /// The modal state of block b (s = 0, 1).
  [[nodiscard]] Scalar modal_state(int b, int s) const noexcept { return s == 0 ? z0_[b] : z1_[b]; }
  /// Sets the modal state of block b; the next predicted_output() reads output().
  void set_modal_state(int b, int s, Scalar value) noexcept {
    (s == 0 ? z0_[b] : z1_[b]) = value;
    predicted_ = false;
  }

 private:
  template <int NB = 1, typename F>
  [[gnu::always_inline]] auto dispatch(F&& f) const noexcept {
    if constexpr (NB == MaxBlocks) {
      return f.template operator()<NB>();
    } else {
      if (nb_ == NB) return f.template operator()<NB>();
      return dispatch<NB + 1>(static_cast<F&&>(f));
    }
  }

  template <int NB>
  [[gnu::always_inline]] void step_n(Scalar u) noexcept {
    std::array<Scalar, NB> n0, n1, r;
    for (int b = 0; b < NB; ++b) {
      n0[b] = (a00_[b] * z0_[b] + a01_[b] * z1_[b]) + b0_[b] * u;
      n1[b] = (a10_[b] * z0_[b] + a11_[b] * z1_[b]) + b1_[b] * u;
      r[b] = p0_[b] * z0_[b] + p1_[b] * z1_[b];
    }
    y_next_ = detail::lti_tree_sum<0, NB>([&](int b) { return r[b]; }) + cb_ * u;
    for (int b = 0; b < NB; ++b) {
      z0_[b] = n0[b];
      z1_[b] = n1[b];
    }
    predicted_ = true;
  }

  int nb_ = 1;
  std::array<Scalar, MaxBlocks> a00_{}, a01_{}, a10_{}, a11_{}, b0_{}, b1_{}, c0_{}, c1_{}, p0_{},
      p1_{};
  Scalar cb_{};
  std::array<Scalar, MaxBlocks> z0_{}, z1_{};
  Scalar y_next_{};
  bool predicted_ = false;
};

}  // namespace smlc
