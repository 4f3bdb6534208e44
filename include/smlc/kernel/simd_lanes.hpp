#pragma once
/// A SIMD-lane scalar type for the kernel: Lanes<T, W> holds W independent values of T (one
/// closed-loop run per lane) and behaves like T under + - * /, comparisons (which give a
/// Mask<T, W>) and the smlc::lanes helpers the kernel is written with (sign, select,
/// is_finite, saturate_unit, abs). Every operation is element-wise with the same IEEE-754
/// operation per lane as the scalar code (no reassociation, no fused multiply-add: build with
/// -ffp-contract=off), so lane l of SlidingModeLearningController<Lanes<double, W>> gives the
/// same bits as SlidingModeLearningController<double> fed lane l's inputs (DESIGN.md section 2).
///
/// Built on GCC/Clang vector extensions (__attribute__((vector_size))): portable C++ code
/// that the compiler maps onto whatever the target has (SSE2 on a default x86-64 build; AVX2 or
/// AVX-512 in function clones, see src/batch/). W = 8 for double fills one AVX-512 register,
/// two AVX2 registers, four SSE2 registers.
///
/// Also here: the lane traits the kernel uses for any scalar (lanes::mask_t, lanes::width_v,
/// lanes::any, lanes::none, lanes::get_lane, lanes::set_lane, lanes::make_status), with the
/// trivial definitions for plain scalars (mask = bool, width 1).
/// Real-time: yes (header only, no allocation, no branches on lane data).
#include <array>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/status.hpp"

namespace smlc::lanes {

namespace detail {
template <typename T>
struct mask_element;
template <>
struct mask_element<double> {
  using type = std::int64_t;
};
template <>
struct mask_element<float> {
  using type = std::int32_t;
};
}  // namespace detail

/// W per-lane booleans (all bits set = true), the result of comparing two Lanes<T, W>.
template <typename T, int W>
struct Mask {
  using element = typename detail::mask_element<T>::type;
  typedef element Vec __attribute__((vector_size(W * sizeof(element))));
  // The alignment stated explicitly: GCC gives a generic vector the alignment of the target
  // of the translation unit (16 on baseline x86-64), while the AVX-512 clone of a loop
  // assumes the full vector size. One alignment for every target keeps them compatible.
  alignas(W * sizeof(element)) Vec v;

  Mask() noexcept : v(Vec{}) {}
  /// Broadcast: every lane true or every lane false.
  Mask(bool b) noexcept : v(Vec{} - static_cast<element>(b)) {}  // NOLINT: implicit, like bool
  static Mask from(Vec x) noexcept {
    Mask m;
    m.v = x;
    return m;
  }
  [[nodiscard]] bool operator[](int i) const noexcept { return v[i] != 0; }
  void set(int i, bool b) noexcept { v[i] = b ? element(-1) : element(0); }

  friend Mask operator&(Mask a, Mask b) noexcept { return from(a.v & b.v); }
  friend Mask operator|(Mask a, Mask b) noexcept { return from(a.v | b.v); }
  friend Mask operator!(Mask a) noexcept { return from(~a.v); }
  Mask& operator&=(Mask b) noexcept { return *this = *this & b; }
  Mask& operator|=(Mask b) noexcept { return *this = *this | b; }
};

/// W values of T in one vector; arithmetic is per lane, in the order written.
template <typename T, int W>
struct Lanes {
  static_assert(std::is_same_v<T, double> || std::is_same_v<T, float>, "double or float lanes");
  static_assert(W >= 2 && (W & (W - 1)) == 0, "a power-of-two lane count");
  using value_type = T;
  typedef T Vec __attribute__((vector_size(W * sizeof(T))));
  static constexpr int width = W;
  alignas(W * sizeof(T)) Vec v;  // see Mask::v

  Lanes() noexcept : v(Vec{}) {}
  /// Broadcast (implicit, like a scalar literal). x - (+0) == x for every x, -0 and NaN included.
  Lanes(T x) noexcept : v(x - Vec{}) {}  // NOLINT: implicit on purpose
  static Lanes from(Vec x) noexcept {
    Lanes r;
    r.v = x;
    return r;
  }
  [[nodiscard]] T operator[](int i) const noexcept { return v[i]; }
  void set(int i, T x) noexcept { v[i] = x; }

  friend Lanes operator+(Lanes a, Lanes b) noexcept { return from(a.v + b.v); }
  friend Lanes operator-(Lanes a, Lanes b) noexcept { return from(a.v - b.v); }
  friend Lanes operator*(Lanes a, Lanes b) noexcept { return from(a.v * b.v); }
  friend Lanes operator/(Lanes a, Lanes b) noexcept { return from(a.v / b.v); }
  friend Lanes operator-(Lanes a) noexcept { return from(-a.v); }
  Lanes& operator+=(Lanes b) noexcept { return *this = *this + b; }
  Lanes& operator-=(Lanes b) noexcept { return *this = *this - b; }
  Lanes& operator*=(Lanes b) noexcept { return *this = *this * b; }

  using M = Mask<T, W>;
  friend M operator<(Lanes a, Lanes b) noexcept { return M::from(a.v < b.v); }
  friend M operator>(Lanes a, Lanes b) noexcept { return M::from(a.v > b.v); }
  friend M operator<=(Lanes a, Lanes b) noexcept { return M::from(a.v <= b.v); }
  friend M operator>=(Lanes a, Lanes b) noexcept { return M::from(a.v >= b.v); }
  friend M operator==(Lanes a, Lanes b) noexcept { return M::from(a.v == b.v); }
  friend M operator!=(Lanes a, Lanes b) noexcept { return M::from(a.v != b.v); }
};

// ---- traits: what the kernel asks of any scalar ---------------------------------------------

template <typename T>
struct traits {
  using mask = bool;
  using value = T;
  using status = StepStatus;
  static constexpr int width = 1;
};
template <typename T, int W>
struct traits<Lanes<T, W>> {
  using mask = Mask<T, W>;
  using value = T;
  using status = std::array<StepStatus, W>;
  static constexpr int width = W;
};

template <typename T>
using mask_t = typename traits<T>::mask;  ///< bool for scalars, Mask<T, W> for lanes
template <typename T>
using value_t = typename traits<T>::value;  ///< the element type (double for Lanes<double, W>)
template <typename T>
using status_t = typename traits<T>::status;  ///< StepStatus, or one per lane
template <typename T>
inline constexpr int width_v = traits<T>::width;
template <typename T>
inline constexpr bool is_scalar_v = traits<T>::width == 1;

/// Lane i of x (x itself for a scalar).
template <typename T>
constexpr T get_lane(T x, int /*lane*/) noexcept {
  return x;
}
template <typename T, int W>
T get_lane(Lanes<T, W> x, int lane) noexcept {
  return x[lane];
}
/// Sets lane i of x (x itself for a scalar), converting like Scalar(value) would.
template <typename T>
constexpr void set_lane(T& x, int /*lane*/, double value) noexcept {
  x = static_cast<T>(value);
}
template <typename T, int W>
void set_lane(Lanes<T, W>& x, int lane, double value) noexcept {
  x.set(lane, static_cast<T>(value));
}

constexpr bool any(bool m) noexcept { return m; }
constexpr bool none(bool m) noexcept { return !m; }
constexpr bool all(bool m) noexcept { return m; }
namespace detail {
/// The OR of the N elements of v by halving: log2(N) vector ORs of the two halves, where a loop
/// over the lanes moves each one out of its register (any() and all() run on every sample of
/// the batched loop).
template <typename E, int N, typename V>
E or_reduce(const V& v) noexcept {
  if constexpr (N == 1) {
    return v[0];
  } else {
    typedef E Half __attribute__((vector_size(N / 2 * sizeof(E))));
    static_assert(sizeof(V) == 2 * sizeof(Half));
    Half lo, hi;
    std::memcpy(&lo, &v, sizeof lo);
    std::memcpy(&hi, reinterpret_cast<const char*>(&v) + sizeof lo, sizeof hi);
    return or_reduce<E, N / 2>(lo | hi);
  }
}
}  // namespace detail

template <typename T, int W>
bool any(Mask<T, W> m) noexcept {
  return detail::or_reduce<typename Mask<T, W>::element, W>(m.v) != 0;
}
template <typename T, int W>
bool none(Mask<T, W> m) noexcept {
  return !any(m);
}
template <typename T, int W>
bool all(Mask<T, W> m) noexcept {
  return none(!m);
}

/// The step status of a sample: non-finite input first, then saturation (scalar: the value;
/// lanes: one per lane).
constexpr StepStatus make_status(bool finite, bool saturated) noexcept {
  return !finite ? StepStatus::kNonFiniteInput
                 : (saturated ? StepStatus::kSaturated : StepStatus::kOk);
}
/// (The codes formed on the mask vectors and narrowed to bytes in one conversion: a per-lane
/// loop would move every lane out of its register on every sample.)
template <typename T, int W>
std::array<StepStatus, W> make_status(Mask<T, W> finite, Mask<T, W> saturated) noexcept {
  using E = typename Mask<T, W>::element;
  static_assert(static_cast<int>(StepStatus::kNonFiniteInput) == 1 &&
                static_cast<int>(StepStatus::kSaturated) == 2);
  const typename Mask<T, W>::Vec code = (~finite.v & E(1)) | (finite.v & saturated.v & E(2));
  typedef std::uint8_t Bytes __attribute__((vector_size(W)));
  const Bytes b = __builtin_convertvector(code, Bytes);
  std::array<StepStatus, W> out;
  static_assert(sizeof out == sizeof b);
  std::memcpy(out.data(), &b, sizeof out);
  return out;
}

// ---- the element-wise helpers of lanes.hpp, per lane, with the scalar results bit for bit ----

/// m ? a : b per lane.
template <typename T, int W>
Lanes<T, W> select(Mask<T, W> m, Lanes<T, W> a, Lanes<T, W> b) noexcept {
  return Lanes<T, W>::from(m.v ? a.v : b.v);
}
/// Per-lane masks.
template <typename T, int W>
Mask<T, W> select(Mask<T, W> m, Mask<T, W> a, Mask<T, W> b) noexcept {
  return Mask<T, W>::from((a.v & m.v) | (b.v & ~m.v));
}
/// sgn with sgn(0) = +0 and sgn(NaN) = +0, as the scalar (x > 0) - (x < 0).
template <typename T, int W>
Lanes<T, W> sign(Lanes<T, W> x) noexcept {
  const Lanes<T, W> zero(T(0));
  return select(x > zero, Lanes<T, W>(T(1)), select(x < zero, Lanes<T, W>(T(-1)), zero));
}
/// clamp(x, -1, 1), NaN passing through, as the scalar version.
template <typename T, int W>
Lanes<T, W> saturate_unit(Lanes<T, W> x) noexcept {
  const Lanes<T, W> one(T(1)), minus_one(T(-1));
  return select(x > one, one, select(x < minus_one, minus_one, x));
}
/// (x - x) == (x - x): false for inf and NaN.
template <typename T, int W>
Mask<T, W> is_finite(Lanes<T, W> x) noexcept {
  const Lanes<T, W> d = x - x;
  return d == d;
}
/// x < 0 ? -x : x (so -0 stays -0, as the scalar version).
template <typename T, int W>
Lanes<T, W> abs(Lanes<T, W> x) noexcept {
  return select(x < Lanes<T, W>(T(0)), -x, x);
}

}  // namespace smlc::lanes

namespace smlc {
using lanes::Lanes;
}  // namespace smlc
