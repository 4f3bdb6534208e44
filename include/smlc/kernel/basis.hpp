#pragma once
/// The learning basis of Eqs. (11)-(14) on the periodic axis (DESIGN.md section 2).
///
/// Positions are measured in units of the knot spacing h = T/N. Shape function i (Fig. 2) is the
/// hat Phi_i(x) = max(0, 1 - |x - i|), support d = 2h (Eq. 14), periodic with period N, so there
/// are N independent coefficients (Phi_0 and Phi_N are one hat). The kernel Ker(t, tau) (Fig. 4)
/// is a triangle of base width sp centred at t, wrapping around the period. The regressor
///   z_i(t) = integral_0^T Ker(t, tau) Phi_i(tau) dtau                      (our reading, Eq.
///   12-13)
/// is the convolution of two triangles: a piecewise cubic, evaluated here exactly by integrating
/// the product of two piecewise-linear functions interval by interval (Simpson's rule is exact
/// for the quadratic product), which has no cancellation for any sp/h.
/// Normalisation: unit area (default; sum_i z_i(t) = 1) or peak one (z scaled by sp/2 in s).
/// Real-time: all functions are noexcept, allocation-free, O(1).
#include <algorithm>
#include <cmath>

namespace smlc {

enum class KernelNormalization : unsigned char {
  kUnitArea = 0,  ///< integral of Ker over tau is 1 (default)
  kPeakOne = 1,   ///< Ker peaks at 1: equivalent to scaling K_L by (sp/2)^2
};

/// Which shape functions Phi_i the learned feedforward is built on.
enum class BasisKind : unsigned char {
  kHat = 0,      ///< N periodic hats of support 2T/N (Eq. 14; the paper's basis, the default)
  kFourier = 1,  ///< the Fourier series of the paper's Section 4: 1, cos, sin of harmonics 1..H
};

namespace basis {

/// Hat function Phi(u) = max(0, 1 - |u|), u in units of h (Fig. 2).
constexpr double hat(double u) noexcept {
  const double a = u < 0 ? -u : u;
  return a < 1.0 ? 1.0 - a : 0.0;
}

/// Unit-area triangular kernel of half-width a (units of h) at offset v: (a - |v|)/a^2.
constexpr double unit_triangle(double v, double a) noexcept {
  const double m = v < 0 ? -v : v;
  return m < a ? (a - m) / (a * a) : 0.0;
}

/// z(u) for a unit-area kernel of half-width a = sp/(2h) centred at the current position and a
/// hat whose centre is u (units of h) away: integral of K(v) Phi(u - v) dv. a = 0: Phi(u).
inline double z_unit_area(double u, double a) noexcept {
  if (!(a > 0)) return hat(u);
  const double au = u < 0 ? -u : u;
  if (au >= a + 1.0) return 0.0;
  // Breakpoints of the integrand on [-a, a]: kernel at -a, 0, a; hat at u-1, u, u+1.
  // Sorted by insertion (six values, fixed order of operations; std::sort's introsort also
  // trips GCC 12's -Warray-bounds at -O3).
  const double pts[6] = {-a, 0.0, a, u - 1.0, u, u + 1.0};
  constexpr int n = 6;
  double sorted[n];
  for (int k = 0; k < n; ++k) {
    const double c = std::clamp(pts[k], -a, a);
    int m = k;
    for (; m > 0 && sorted[m - 1] > c; --m) sorted[m] = sorted[m - 1];
    sorted[m] = c;
  }
  double sum = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double lo = sorted[k];
    const double hi = sorted[k + 1];
    if (!(hi > lo)) continue;
    const double mid = 0.5 * (lo + hi);
    const double f_lo = unit_triangle(lo, a) * hat(u - lo);
    const double f_mid = unit_triangle(mid, a) * hat(u - mid);
    const double f_hi = unit_triangle(hi, a) * hat(u - hi);
    sum += (hi - lo) * (f_lo + 4.0 * f_mid + f_hi) / 6.0;
  }
  return sum;
}

/// Half-width in units of h of the window of shape functions with z != 0: sp/(2h) + 1.
constexpr double window_half_width(double sp_over_h) noexcept { return 0.5 * sp_over_h + 1.0; }

/// Largest number of (unwrapped) shape-function indices j with z_j != 0 at any position.
inline int max_active(double sp_over_h) noexcept {
  // j ranges over the open interval (x - w, x + w): at most ceil(2w) integers.
  return static_cast<int>(std::ceil(2.0 * window_half_width(sp_over_h)));
}

/// First unwrapped index j of the window at position x (units of h): the smallest integer
/// > x - w (with a guard so that a boundary index, whose z is 0 anyway, is not dropped).
inline long first_active(double x, double sp_over_h) noexcept {
  return static_cast<long>(std::floor(x - window_half_width(sp_over_h))) + 1;
}

/// z for unwrapped index j at position x with the chosen normalisation; scale_s is sp/2 in s
/// for peak-one and 1 for unit area.
inline double z_at(double x, long j, double sp_over_h, double norm_scale) noexcept {
  return norm_scale * z_unit_area(x - static_cast<double>(j), 0.5 * sp_over_h);
}

/// Fourier basis (BasisKind::kFourier), N = 2H + 1 coefficients, global support:
///   Phi_0 = 1,  Phi_{2h-1}(t) = cos(2 pi h t/T),  Phi_{2h}(t) = sin(2 pi h t/T),  h = 1..H.
/// The kernel of Fig. 4 (unit-area triangle of base sp, centred, wrapping the period) maps each
/// harmonic onto itself, scaled by its Fourier transform at h/T and without phase:
///   z_i = G_h Phi_i,  G_h = (sin(x)/x)^2,  x = pi h sp / (2T)  (G_0 = 1; sp = 0: G_h = 1),
/// times norm_scale (1, or sp/2 in s for peak one), as for the hats.
inline double fourier_gain(int harmonic, double sp_over_period) noexcept {
  const double x = 3.14159265358979323846 * harmonic * sp_over_period * 0.5;
  if (!(x > 0)) return 1.0;
  const double r = std::sin(x) / x;
  return r * r;
}

/// The Fourier regressor z_i at phase fraction f in [0, 1) (index i in 0 .. 2H), given the
/// harmonic's gain (fourier_gain() x norm_scale). The angle is reduced to one turn first
/// ((h f) mod 1), so that its rounding does not grow with h.
inline double fourier_z(double fraction, int index, double gain) noexcept {
  if (index == 0) return gain;
  const int h = (index + 1) / 2;
  double turns = static_cast<double>(h) * fraction;
  turns -= std::floor(turns);
  const double angle = 6.28318530717958647692 * turns;
  return gain * ((index & 1) != 0 ? std::cos(angle) : std::sin(angle));
}

}  // namespace basis
}  // namespace smlc
