#pragma once
/// Seeded, portable random numbers for the disturbance generators (DESIGN.md section 2:
/// reproducibility). Every random source in smlc draws from its own std::mt19937_64, seeded
/// with derive_seed(scenario seed, stream id). std::mt19937_64's output sequence is fixed by
/// the C++ standard; the uniform and normal transforms below are written here from IEEE-754
/// basic operations only (+ - * / sqrt, exactly rounded everywhere; no libm log/sin/cos, whose
/// last bit differs between C libraries), so the same seed gives the same bits on every
/// conforming platform built with -ffp-contract=off.
/// Real-time: the generators are noexcept and allocation-free.
#include <cmath>
#include <cstdint>
#include <random>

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

/// Natural logarithm of a positive, finite, normal x from basic IEEE operations only:
/// x = 2^e m with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(f), f = (m - 1)/(m + 1), |f| < 0.172,
/// summed as an odd series to f^23 (truncation < 1e-19 relative). Accurate to a few ulp and
/// identical on every IEEE-754 platform. Real-time: yes.
inline double portable_log(double x) noexcept {
  int e = 0;
  double m = std::frexp(x, &e);  // exact: x = m 2^e, m in [0.5, 1)
  if (m < 0.70710678118654752440) {
    m = m * 2.0;
    e -= 1;
  }
  const double f = (m - 1.0) / (m + 1.0);
  const double f2 = f * f;
  // Horner over 1/(2n+1), n = 11 .. 0.
  double p = 1.0 / 23.0;
  for (int n = 10; n >= 0; --n) p = p * f2 + 1.0 / static_cast<double>(2 * n + 1);
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // ln 2 split (fdlibm): hi has
  constexpr double kLn2Lo = 1.90821492927058770002e-10;  // trailing zeros, e*hi is exact
  const double de = static_cast<double>(e);
  return de * kLn2Hi + (2.0 * f * p + de * kLn2Lo);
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
    do {
      u = 2.0 * uniform_from_bits(engine_()) - 1.0;
      v = 2.0 * uniform_from_bits(engine_()) - 1.0;
      s = u * u + v * v;
    } while (!(s < 1.0) || s == 0.0);
    const double factor = std::sqrt(-2.0 * portable_log(s) / s);
    cached_ = v * factor;
    has_cached_ = true;
    return u * factor;
  }

  /// Uniform double in [0, 1) from the same engine.
  double uniform() noexcept { return uniform_from_bits(engine_()); }

 private:
  std::mt19937_64 engine_{0};
  double cached_ = 0.0;
  bool has_cached_ = false;
};

}  // namespace smlc
