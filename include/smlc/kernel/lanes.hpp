#pragma once
/// Element-wise helpers that the kernel is written with, so that the same code runs on a
/// scalar (double, float) or on a SIMD-lane type that provides the same overloads.
/// Real-time: yes (no branches on data beyond what the scalar type itself implies).
#include <cmath>

namespace smlc::lanes {

/// sgn with sgn(0) = 0 (DESIGN.md section 2); a signed zero stays zero (+0, as does NaN).
/// Written as two selects of constants, which compile to compare-and-mask instructions: no
/// branch on the sign of s and no integer-to-float conversion on the controller's serial path
/// (the same values as (x > 0) - (x < 0) converted to T).
template <typename T>
constexpr T sign(T x) noexcept {
  const T pos = x > T(0) ? T(1) : T(0);
  return x < T(0) ? T(-1) : pos;
}

/// sat(x) = clamp(x, -1, 1): the boundary-layer replacement of sgn.
template <typename T>
constexpr T saturate_unit(T x) noexcept {
  return x > T(1) ? T(1) : (x < T(-1) ? T(-1) : x);
}

template <typename T>
constexpr bool is_finite(T x) noexcept {
  // Written without std::isfinite so that it stays correct under -ffast-math-free builds and is
  // constexpr: finite numbers are exactly those whose difference with themselves is zero.
  return (x - x) == (x - x);
}

template <typename T>
constexpr T select(bool mask, T if_true, T if_false) noexcept {
  return mask ? if_true : if_false;
}

template <typename T>
constexpr T abs(T x) noexcept {
  return x < T(0) ? -x : x;
}

}  // namespace smlc::lanes
