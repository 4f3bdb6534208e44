#pragma once
// The complex amplitude of harmonic h of one period of a sampled signal (a test helper of the
// peers' rate tests): (1/n) sum_i e[j n + i] exp(-2 pi i h i / n), period j (0-based) of n samples.
#include <complex>
#include <cstdint>
#include <numbers>
#include <vector>

namespace smlc::test {

inline std::complex<double> period_bin(const std::vector<double>& e, std::int64_t n, int j, int h) {
  std::complex<double> s = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    s += e[static_cast<std::size_t>(j * n + i)] *
         std::polar(1.0, -2 * std::numbers::pi * h * static_cast<double>(i) / n);
  }
  return s / static_cast<double>(n);
}

}  // namespace smlc::test
