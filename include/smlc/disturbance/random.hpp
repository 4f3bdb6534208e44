#pragma once
/// Seeded, portable random numbers for the disturbance generators (DESIGN.md section 2:
/// reproducibility). Every random source in smlc draws from its own std::mt19937_64, seeded
/// with derive_seed(scenario seed, stream id). std::mt19937_64's output sequence is fixed by
/// the C++ standard; the uniform and normal transforms below are written here from IEEE-754
/// basic operations only (+ - * / sqrt, exactly rounded everywhere; no libm log/sin/cos, whose
/// last bit differs between C libraries), so the same seed gives the same bits on every
/// conforming platform built with -ffp-contract=off.
/// Real-time: the generators are noexcept and allocation-free.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <span>

#include "smlc/kernel/lanes.hpp"
#include "smlc/kernel/simd_lanes.hpp"

namespace smlc {

/// SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix.
constexpr std::uint64_t splitmix64_mix(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// The seed of random stream `stream_id` of a scenario with seed `seed`: output number
/// stream_id + 1 of a SplitMix64 generator started at `seed`, i.e.
///   splitmix64_mix(seed + (stream_id + 1) * 0x9E3779B97F4A7C15)   (mod 2^64).
/// Different streams of one seed and the same stream of different seeds are decorrelated.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream_id) noexcept {
  return splitmix64_mix(seed + (stream_id + 1) * 0x9E3779B97F4A7C15ULL);
}

/// ln(m 2^e) from frexp's parts (m in [0.5, 1), e as a double), on a double or on SIMD lanes
/// (smlc/kernel/simd_lanes.hpp: the same operations per lane, so the same bits): portable_log's
/// arithmetic. Real-time: yes.
template <typename S>
S log_of_frexp(S m, S e) noexcept {
  const auto low = m < S(0.70710678118654752440);  // m in [sqrt(1/2), sqrt(2)) after this
  m = lanes::select(low, m * S(2.0), m);
  e = lanes::select(low, e - S(1.0), e);  // exact: e is a small integer
  const S f = (m - S(1.0)) / (m + S(1.0));
  const S f2 = f * f;
  // Horner over 1/(2n+1), n = 11 .. 0.
  S p(1.0 / 23.0);
  for (int n = 10; n >= 0; --n) p = p * f2 + S(1.0 / static_cast<double>(2 * n + 1));
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // ln 2 split (fdlibm): hi has
  constexpr double kLn2Lo = 1.90821492927058770002e-10;  // trailing zeros, e*hi is exact
  return e * S(kLn2Hi) + (S(2.0) * f * p + e * S(kLn2Lo));
}

/// Natural logarithm of a positive, finite, normal x from basic IEEE operations only:
/// x = 2^e m with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(f), f = (m - 1)/(m + 1), |f| < 0.172,
/// summed as an odd series to f^23 (truncation < 1e-19 relative). Accurate to a few ulp and
/// identical on every IEEE-754 platform. Real-time: yes.
inline double portable_log(double x) noexcept {
  int e = 0;
  const double m = std::frexp(x, &e);  // exact: x = m 2^e, m in [0.5, 1)
  return log_of_frexp(m, static_cast<double>(e));
}

/// Uniform double in [0, 1) from the top 53 bits of a 64-bit draw.
constexpr double uniform_from_bits(std::uint64_t bits) noexcept {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

/// Standard normal deviates by Marsaglia's polar method on std::mt19937_64 (two per accepted
/// pair; the second is cached). Portable bit for bit (see the file comment).
class PortableNormal {
 public:
  PortableNormal() = default;
  explicit PortableNormal(std::uint64_t seed) noexcept : engine_(seed) {}

  void seed(std::uint64_t s) noexcept {
    engine_.seed(s);
    has_cached_ = false;
  }

  /// One N(0, 1) deviate. Real-time: yes (rejection loop: 1.27 pairs per accepted pair on
  /// average; bounded in practice).
  double operator()() noexcept {
    if (has_cached_) {
      has_cached_ = false;
      return cached_;
    }
    double u, v, s;
    draw_pair(u, v, s);
    const double factor = std::sqrt(-2.0 * portable_log(s) / s);
    cached_ = v * factor;
    has_cached_ = true;
    return u * factor;
  }

  /// The next out.size() deviates, in order: what out.size() calls of operator() return, with
  /// the same bits and the same engine state after (a deviate left over stays cached). The
  /// transforms of kBlock consecutive pairs run together on SIMD lanes, so their logarithms'
  /// Horner chains overlap instead of following one another. Real-time: yes.
  void fill(std::span<double> out) noexcept {
    constexpr int kBlock = 8;
    using S = lanes::Lanes<double, kBlock>;
    std::size_t i = 0;
    const std::size_t n = out.size();
    if (n > 0 && has_cached_) {
      has_cached_ = false;
      out[i++] = cached_;
    }
    while (i < n) {
      const std::size_t pairs = std::min<std::size_t>(kBlock, (n - i + 1) / 2);
      S u(0.0), v(0.0), s(0.5), m(0.5), e(0.0);  // unused lanes: ln(0.5) / 0.5, finite
      for (std::size_t p = 0; p < pairs; ++p) {
        const int lane = static_cast<int>(p);
        double up, vp, sp;
        draw_pair(up, vp, sp);
        int ep = 0;
        u.set(lane, up);
        v.set(lane, vp);
        s.set(lane, sp);
        m.set(lane, std::frexp(sp, &ep));
        e.set(lane, static_cast<double>(ep));
      }
      const S q = S(-2.0) * log_of_frexp(m, e) / s;  // operator()'s -2 ln(s) / s per lane
      for (std::size_t p = 0; p < pairs; ++p) {
        const int lane = static_cast<int>(p);
        const double factor = std::sqrt(q[lane]);
        out[i++] = u[lane] * factor;
        if (i < n) {
          out[i++] = v[lane] * factor;
        } else {
          cached_ = v[lane] * factor;
          has_cached_ = true;
        }
      }
    }
  }

  /// Uniform double in [0, 1) from the same engine.
  double uniform() noexcept { return uniform_from_bits(engine_()); }

  /// The next deviate of each of W generators at once (lane l: what g[l]() would return), with
  /// the transform's logarithm and division on SIMD lanes (S = Lanes<double, W>; S = double,
  /// W = 1 is operator()). The draws of each engine are its own, in its own order; generators
  /// drawn in step (the usual case) all take their cached value, or all a new pair.
  template <typename S, std::size_t W>
  static S next(const std::array<PortableNormal*, W>& g) noexcept {
    S out(0.0), u(0.0), v(0.0), s(0.5), m(0.5), e(0.0);
    std::array<bool, W> drew{};
    bool fresh = false;
    for (std::size_t l = 0; l < W; ++l) {
      PortableNormal& n = *g[l];
      const int lane = static_cast<int>(l);
      if (n.has_cached_) {
        n.has_cached_ = false;
        lanes::set_lane(out, lane, n.cached_);
        continue;
      }
      fresh = drew[l] = true;
      double ul, vl, sl;
      n.draw_pair(ul, vl, sl);
      int el = 0;
      lanes::set_lane(u, lane, ul);
      lanes::set_lane(v, lane, vl);
      lanes::set_lane(s, lane, sl);
      lanes::set_lane(m, lane, std::frexp(sl, &el));
      lanes::set_lane(e, lane, static_cast<double>(el));
    }
    if (!fresh) return out;
    const S q = S(-2.0) * log_of_frexp(m, e) / s;
    for (std::size_t l = 0; l < W; ++l) {
      PortableNormal& n = *g[l];
      const int lane = static_cast<int>(l);
      if (!drew[l]) continue;  // took its cached value
      const double factor = std::sqrt(lanes::get_lane(q, lane));
      n.cached_ = lanes::get_lane(v, lane) * factor;
      n.has_cached_ = true;
      lanes::set_lane(out, lane, lanes::get_lane(u, lane) * factor);
    }
    return out;
  }

 private:
  // The polar method's accepted point (u, v) in the unit disc, s = u^2 + v^2 in (0, 1).
  void draw_pair(double& u, double& v, double& s) noexcept {
    do {
      u = 2.0 * uniform_from_bits(engine_()) - 1.0;
      v = 2.0 * uniform_from_bits(engine_()) - 1.0;
      s = u * u + v * v;
    } while (!(s < 1.0) || s == 0.0);
  }

  std::mt19937_64 engine_{0};
  double cached_ = 0.0;
  bool has_cached_ = false;
};

}  // namespace smlc
