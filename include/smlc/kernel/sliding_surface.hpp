#pragma once
/// The sliding variable of Eq. (8), s = de/dt + Lambda e + Gamma integral(e), in discrete time
/// with the pinned conventions of DESIGN.md section 2:
///   de[k] = (e[k] - e[k-1]) * fs with e[-1] = 0; I[k] = I[k-1] + dt e[k]; s = de + Lambda e +
///   Gamma I.
/// Shared, bit for bit, by the SMLC and the equivalent PD/PID.
/// Real-time: yes (noexcept, allocation-free, O(1)).
#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/simd_lanes.hpp"

namespace smlc {

/// Eq. (10): u = w - K s - Q sw, where sw is sgn(s) (or sat(s/phi)). The PD/PID evaluates this
/// same expression with w = 0 and Q = 0 so that it agrees with the SMLC to the bit.
template <typename Scalar>
constexpr Scalar control_law(Scalar w, Scalar k, Scalar s, Scalar q, Scalar sw) noexcept {
  return w - k * s - q * sw;
}

/// sgn(s), or sat(s/phi) when a boundary layer phi > 0 is set.
template <typename Scalar>
constexpr Scalar switching(Scalar s, Scalar inv_phi, bool boundary_layer) noexcept {
  return boundary_layer ? lanes::saturate_unit(s * inv_phi) : lanes::sign(s);
}

template <typename Scalar>
struct SlidingSurface {
  Scalar lambda{};    // Lambda in Eq. (8), 1/s
  Scalar gamma{};     // Gamma in Eq. (8), 1/s^2
  Scalar fs{};        // 1/dt, Hz (a multiplication instead of a division by dt)
  Scalar dt{};        // dt, s
  Scalar e_prev{};    // e[k-1], um
  Scalar integral{};  // I[k-1], um*s
  // after a non-finite sample: de restarts from the next good one (bool; per lane for Lanes)
  lanes::mask_t<Scalar> restart_derivative = false;

  /// Candidate values for this sample; commit() makes them the state.
  struct Candidate {
    Scalar s;
    Scalar integral;
  };

  [[nodiscard]] constexpr Candidate evaluate(Scalar e) const noexcept {
    const Scalar de = lanes::select(restart_derivative, Scalar(0), (e - e_prev) * fs);
    const Scalar i_new = integral + dt * e;
    return {de + lambda * e + gamma * i_new, i_new};
  }
  constexpr void commit(Scalar e, const Candidate& c, bool freeze_integral) noexcept {
    e_prev = e;
    if (!freeze_integral) integral = c.integral;
    restart_derivative = false;
  }
  /// commit() for the lanes where `take` is set; the other lanes had a non-finite sample: their
  /// state is frozen and their derivative restarts (with take true, this is commit()).
  constexpr void commit(Scalar e, const Candidate& c, lanes::mask_t<Scalar> freeze_integral,
                        lanes::mask_t<Scalar> take) noexcept {
    e_prev = lanes::select(take, e, e_prev);
    integral = lanes::select(take & !freeze_integral, c.integral, integral);
    restart_derivative = !take;
  }
  constexpr void reset() noexcept {
    e_prev = Scalar(0);
    integral = Scalar(0);
    restart_derivative = false;
  }
};

}  // namespace smlc
