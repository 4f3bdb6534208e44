// Disturbance generators (Eq. 23 composite sinusoid, runout table, seeded white noise) and the
// portable random numbers behind them.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <vector>

#include "smlc/disturbance/disturbance.hpp"
#include "smlc/disturbance/random.hpp"
#include "smlc/kernel/simd_lanes.hpp"

namespace {

using namespace smlc;

std::vector<double> generate(const SignalSpec& spec, double fs, std::uint64_t seed, int n) {
  SignalGenerator g(spec, fs, seed);
  std::vector<double> out(static_cast<std::size_t>(n));
  // Uneven blocks: the sequence must not depend on how it is cut.
  std::size_t k = 0;
  for (std::size_t b = 1; k < out.size(); b = b * 3 + 1) {
    const std::size_t len = std::min(b, out.size() - k);
    g.fill(std::span<double>(out.data() + k, len));
    k += len;
  }
  return out;
}

TEST(Random, DeriveSeedSeparatesStreamsAndSeeds) {
  EXPECT_NE(derive_seed(1, 0), derive_seed(1, 1));
  EXPECT_NE(derive_seed(1, 0), derive_seed(2, 0));
  // SplitMix64: stream i of seed s is output i + 1 of the generator started at s.
  EXPECT_EQ(derive_seed(7, 0), splitmix64_mix(7 + 0x9E3779B97F4A7C15ULL));
}

TEST(Random, PortableLogMatchesLibm) {
  // A few ulp (the series is summed in double; libm is within 1 ulp of exact): 4e-16 relative
  // or 1e-300 absolute near x = 1 where ln x -> 0.
  for (double x : {1e-300, 1e-10, 0.001, 0.3, 0.70710678, 0.9999999, 1.0, 1.0000001, 1.5, 2.0, 3.7,
                   1e5, 1e300}) {
    const double want = std::log(x);
    EXPECT_NEAR(portable_log(x), want, 4e-16 * std::abs(want) + 1e-300) << x;
  }
  PortableNormal u(3);
  for (int i = 0; i < 10000; ++i) {
    const double x = u.uniform() + 1e-3;
    EXPECT_NEAR(portable_log(x), std::log(x), 4e-16 * std::abs(std::log(x)) + 2.3e-16) << x;
  }
}

// PortableNormal::next draws W generators at once with the transform on lanes: each lane gives
// its generator's own sequence, bit for bit, also when the generators are out of step (some
// with a cached deviate, some without).
template <int W>
void expect_lanes_draw_as_scalars() {
  std::array<PortableNormal, W> lanes_g, scalar_g;
  std::array<PortableNormal*, W> ptr{};
  for (int l = 0; l < W; ++l) {
    lanes_g[l].seed(derive_seed(7, static_cast<std::uint64_t>(l)));
    scalar_g[l].seed(derive_seed(7, static_cast<std::uint64_t>(l)));
    ptr[l] = &lanes_g[l];
    if (l % 2 == 1) {  // out of step: odd lanes one deviate ahead
      (void)lanes_g[l]();
      (void)scalar_g[l]();
    }
  }
  for (int i = 0; i < 2001; ++i) {
    const smlc::Lanes<double, W> x = PortableNormal::next<smlc::Lanes<double, W>>(ptr);
    for (int l = 0; l < W; ++l) {
      const double want = scalar_g[l]();
      EXPECT_EQ(std::memcmp(&want, &x.v[l], sizeof want), 0) << W << " lanes, lane " << l;
    }
  }
}

TEST(Random, NormalOnLanesDrawsEachGeneratorsOwnSequence) {
  expect_lanes_draw_as_scalars<8>();
  expect_lanes_draw_as_scalars<4>();
  expect_lanes_draw_as_scalars<2>();
}

// PortableNormal::fill gives what one call per deviate gives, bit for bit, whatever the chunk
// sizes (odd ones leave a deviate cached for the next call or fill) and mixed with calls.
TEST(Random, FillDrawsWhatOneCallPerDeviateDraws) {
  PortableNormal filled(derive_seed(11, 3)), called(derive_seed(11, 3));
  std::vector<double> chunk;
  int compared = 0;
  for (const std::size_t n : {1, 2, 3, 7, 8, 15, 16, 17, 255, 256, 1000, 0, 5}) {
    chunk.assign(n, 0.0);
    filled.fill(chunk);
    for (std::size_t i = 0; i < n; ++i, ++compared) {
      const double want = called();
      ASSERT_EQ(std::memcmp(&want, &chunk[i], sizeof want), 0) << "chunk of " << n << ", " << i;
    }
    if (n % 3 == 1) {  // a call between fills takes the cached deviate when there is one
      const double a = filled(), b = called();
      ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "the call after a chunk of " << n;
    }
  }
  EXPECT_EQ(compared, 1585);  // the sum of the chunk sizes
}

TEST(Random, NormalHasUnitVarianceAndZeroMean) {
  PortableNormal g(derive_seed(42, 1));
  const int n = 200000;
  double s = 0, s2 = 0, s4 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = g();
    s += x;
    s2 += x * x;
    s4 += x * x * x * x;
  }
  // 5 standard errors: mean se 1/sqrt(n); variance se sqrt(2/n); 4th moment se sqrt(96/n).
  EXPECT_NEAR(s / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
}

TEST(Disturbance, SameSeedSameBitsOtherSeedOtherBits) {
  SignalSpec spec;
  spec.sinusoids.push_back(eq23_disturbance(60.0));
  spec.noises.push_back({0.005, 1});
  const auto a = generate(spec, 100e3, 11, 5000);
  const auto b = generate(spec, 100e3, 11, 5000);
  const auto c = generate(spec, 100e3, 12, 5000);
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
  EXPECT_NE(0, std::memcmp(a.data(), c.data(), a.size() * sizeof(double)));
}

// with_seed: the generator built for one seed, re-seeded, draws what the generator built for
// the other seed draws (every component kind: tabulated and fixed-point sinusoids, runout,
// white and shaped noise), bit for bit; and re-seeding a generator that has run restarts its
// noise only.
TEST(Disturbance, WithSeedIsTheGeneratorConstructedWithThatSeed) {
  SignalSpec spec;
  spec.sinusoids.push_back(eq23_disturbance(60.0));
  spec.sinusoids.push_back(eq23_disturbance(61.2345678));  // fixed point: no small rational
  spec.runouts.push_back({120.0, {0.0, 1.0, 0.5, -0.25}});
  spec.noises.push_back({0.005, 1});
  spec.noises.push_back({0.002, 7});
  spec.shaped.push_back({{{2500.0, 0.05, 0.01, 3}, {7000.0, 0.02, 0.003, 4}}});
  constexpr double kRate = 100e3;
  const SignalGenerator built(spec, kRate, 11, "test");
  for (const std::uint64_t seed : {11u, 12u, 999u}) {
    SignalGenerator expected(spec, kRate, seed, "test");
    SignalGenerator got = built.with_seed(seed);
    std::vector<double> a(3001), b(3001);
    expected.fill(a);
    got.fill(b);
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double))) << seed;
  }
  // After 100 samples: the periodic parts continue, the noise restarts from the new seed.
  SignalSpec periodic = spec;
  periodic.noises.clear();
  periodic.shaped.clear();
  SignalGenerator ran(periodic, kRate, 11, "test");
  std::vector<double> skip(100), a(500), b(500);
  ran.fill(skip);
  SignalGenerator again = ran.with_seed(5);
  ran.fill(a);
  again.fill(b);
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double)));
  EXPECT_EQ(again.position(), 600);
}

TEST(Disturbance, Eq23MatchesItsFormulaTabulatedAndFixedPoint) {
  // 60 Hz at 100 kHz is tabulated (fs/f0 = 5000/3); 61.2345678 Hz has no small rational form
  // and runs from the fixed-point phase. Tolerance: the phase is exact to 2^-53 period in both,
  // so the difference to the formula in double is a few ulp of 2 pi h f0 t: 1e-14 A.
  for (double f0 : {60.0, 61.2345678}) {
    SignalSpec spec;
    spec.sinusoids.push_back(eq23_disturbance(f0));
    const auto d = generate(spec, 100e3, 0, 20000);
    for (int k = 0; k < 20000; k += 7) {
      const double th = 2.0 * std::numbers::pi * f0 * k / 100e3;
      const double want =
          0.01 * (0.1 + std::sin(th) + 0.5 * std::sin(2 * th) + 0.25 * std::sin(4 * th));
      EXPECT_NEAR(d[static_cast<std::size_t>(k)], want, 1e-14) << "f0 " << f0 << " k " << k;
    }
  }
}

TEST(Disturbance, RunoutTableInterpolatesOnePeriod) {
  SignalSpec spec;
  spec.runouts.push_back({100.0, {0.0, 1.0, 0.0, -1.0}});  // 1000 samples per period at 100 kHz
  const auto d = generate(spec, 100e3, 0, 2000);
  EXPECT_DOUBLE_EQ(d[0], 0.0);
  EXPECT_DOUBLE_EQ(d[250], 1.0);
  EXPECT_DOUBLE_EQ(d[125], 0.5);
  EXPECT_DOUBLE_EQ(d[875], -0.5);  // wraps from -1 at 750 back to 0 at 1000
  EXPECT_DOUBLE_EQ(d[1250], 1.0);  // periodic
}

TEST(Disturbance, AmplitudeStepPhaseJumpAndFrequencyChange) {
  SignalSpec spec;
  spec.sinusoids.push_back({50.0, 0.0, {{1, 1.0, 0.0}}});
  SignalGenerator g(spec, 10e3, 0);
  std::vector<double> a(100);
  g.fill(a);  // k = 0..99
  ASSERT_TRUE(g.scale(-1, 2.0));
  const double v100 = g.next();
  EXPECT_NEAR(v100, 2.0 * std::sin(2 * std::numbers::pi * 50.0 * 100 / 10e3), 1e-15);
  ASSERT_TRUE(g.phase_jump(0, std::numbers::pi));  // a whole number of samples: stays tabulated
  const double v101 = g.next();
  EXPECT_NEAR(v101, -2.0 * std::sin(2 * std::numbers::pi * 50.0 * 101 / 10e3), 1e-15);
  ASSERT_TRUE(g.phase_jump(0, 0.1));  // not a whole sample: continues in fixed point
  const double v102 = g.next();
  EXPECT_NEAR(v102, -2.0 * std::sin(2 * std::numbers::pi * 50.0 * 102 / 10e3 + 0.1), 1e-13);
  // Frequency change with a continuous phase: the next sample advances by the new increment.
  ASSERT_TRUE(g.set_frequency(0, 75.0));
  const double ph103 = 2 * std::numbers::pi * 50.0 * 103 / 10e3 + 0.1 + std::numbers::pi;
  EXPECT_NEAR(g.next(), 2.0 * std::sin(ph103), 1e-13);
  EXPECT_NEAR(g.next(), 2.0 * std::sin(ph103 + 2 * std::numbers::pi * 75.0 / 10e3), 1e-13);
  EXPECT_FALSE(g.scale(3, 1.0));
  EXPECT_FALSE(g.set_frequency(0, 6000.0));  // above Nyquist
}

TEST(Disturbance, ValidationNamesFieldValueAndRule) {
  SignalSpec spec;
  spec.sinusoids.push_back({20000.0, 0.0, {{4, 1.0, 0.0}}});
  spec.noises.push_back({-1.0, 0});
  spec.runouts.push_back({60.0, {1.0}});
  try {
    SignalGenerator g(spec, 100e3, 0, "input_disturbance");
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("input_disturbance.sinusoids[0].f0_hz = 20000: harmonic 4 at 80000 Hz must "
                     "lie below Nyquist fs/2 = 50000 Hz"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("input_disturbance.noises[0].std_dev = -1: must be finite and >= 0"),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("input_disturbance.runouts[0].samples: 1 given"), std::string::npos) << m;
  }
}

}  // namespace
