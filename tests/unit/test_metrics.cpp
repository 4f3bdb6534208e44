// Metrics of DESIGN.md section 7 against closed forms, and Welch's PSD against SciPy.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "smlc/analysis/metrics.hpp"

namespace sa = smlc::analysis;
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<double> signal(std::int64_t n, double fs, auto&& f) {
  std::vector<double> x(static_cast<std::size_t>(n));
  for (std::int64_t k = 0; k < n; ++k) x[k] = f(static_cast<double>(k) / fs);
  return x;
}

TEST(Metrics, GeometryOf100kHzAt60HzIs5000SamplesIn3Periods) {
  const auto g = sa::record_geometry(100e3, 1.0 / 60.0);
  EXPECT_EQ(g.window_samples, 5000);
  EXPECT_EQ(g.window_periods, 3);
  EXPECT_TRUE(g.repeat_window_exact);
  // Learning period j holds ceil((j-1) fs T) <= k < ceil(j fs T) (DESIGN.md section 2).
  EXPECT_EQ(sa::period_start(g, 0), 0);
  EXPECT_EQ(sa::period_start(g, 1), 1667);
  EXPECT_EQ(sa::period_start(g, 2), 3334);
  EXPECT_EQ(sa::period_start(g, 3), 5000);
  EXPECT_EQ(sa::complete_periods(g, 4999), 2);
  EXPECT_EQ(sa::complete_periods(g, 5000), 3);
  const auto steady = sa::steady_window(g, 20000);
  EXPECT_EQ(steady.begin, 15000);  // one window = 3 periods covers the required 3 periods
  EXPECT_EQ(steady.end, 20000);
  const auto avg = sa::averaging_window(g, 20000);
  EXPECT_EQ(avg.begin, 10000);  // half of 4 windows
  EXPECT_EQ(avg.end, 20000);
}

TEST(Metrics, GeometryAt1kHzAnd1HzNeedsThreeWindows) {
  const auto g = sa::record_geometry(1e3, 1.0);
  EXPECT_EQ(g.window_samples, 1000);
  EXPECT_EQ(g.window_periods, 1);
  const auto steady = sa::steady_window(g, 10500);
  EXPECT_EQ(steady.begin, 7000);  // the last 3 whole windows, the half-window tail left out
  EXPECT_EQ(steady.end, 10000);
}

TEST(Metrics, IrrationalRatioFallsBackToNearestSamplesAndSaysSo) {
  // fs T = 530.516...: no P/Q with Q <= 1000 within 1e-9 (checked by enumeration in Python).
  const auto g = sa::record_geometry(100e3, 1.0 / (60.0 * kPi));
  EXPECT_FALSE(g.repeat_window_exact);
  EXPECT_EQ(g.window_samples, std::llround(3 * 100e3 / (60.0 * kPi)));
}

TEST(Metrics, BadGeometryArgumentsAreNamed) {
  try {
    (void)sa::record_geometry(std::nan(""), 1.0);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "sample_rate_hz = nan: must be positive and finite, Hz");
  }
  try {
    (void)sa::record_geometry(1000, 0.0015);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "period_s = 0.0015: must span at least 2 samples (1.5 at 1000 Hz)");
  }
}

TEST(Metrics, HarmonicsByProjectionRecoverAmplitudesWithoutLeakage) {
  const double fs = 100e3;
  const auto g = sa::record_geometry(fs, 1.0 / 60.0);
  const auto x = signal(20000, fs, [](double t) {
    return 0.3 + 2.0 * std::sin(2 * kPi * 60 * t + 0.4) + 0.5 * std::cos(2 * kPi * 240 * t) +
           0.01 * std::sin(2 * kPi * 180 * t);
  });
  const auto r = sa::steady_window(g, 20000);
  // Tolerance: 5000-term sums of O(1) values, rounding ~5000 * 1e-16 relative.
  EXPECT_NEAR(sa::harmonic_amplitude(x, r, g, 0.0), 0.3, 1e-12);
  EXPECT_NEAR(sa::harmonic_amplitude(x, r, g, 60.0), 2.0, 1e-12);
  EXPECT_NEAR(sa::harmonic_amplitude(x, r, g, 120.0), 0.0, 1e-12);
  EXPECT_NEAR(sa::harmonic_amplitude(x, r, g, 180.0), 0.01, 1e-12);
  EXPECT_NEAR(sa::harmonic_amplitude(x, r, g, 240.0), 0.5, 1e-12);
  // A window that is not whole (one period of 1666.67 samples) leaks: the check can fail.
  const sa::SampleRange part{0, 1666};
  EXPECT_GT(std::abs(sa::harmonic_amplitude(x, part, g, 240.0) - 0.5), 1e-4);
}

TEST(Metrics, RmsPeakToPeakAndPeriods) {
  const double fs = 1e3;
  const auto g = sa::record_geometry(fs, 0.1);  // 100 samples per period
  // Decaying per period: period j has amplitude 2^-(j-1).
  const auto x = signal(1000, fs, [](double t) {
    const double j = std::floor(t / 0.1 + 1e-9);
    return std::pow(0.5, j) * std::sin(2 * kPi * 10 * t);
  });
  const std::vector<double> u(x.size(), -3.0);
  const auto m = sa::compute_metrics(x, u, g, std::vector<double>{10.0});
  ASSERT_EQ(m.period_rms_um.size(), 10u);
  for (std::size_t j = 0; j < 10; ++j) {
    // A whole cycle of a sine: RMS = A/sqrt(2) (rounding of 100-term sums).
    EXPECT_NEAR(m.period_rms_um[j], std::pow(0.5, j) / std::sqrt(2.0), 1e-14);
    EXPECT_NEAR(m.period_peak_to_peak_um[j], 2 * std::pow(0.5, j), 1e-3 * std::pow(0.5, j));
  }
  ASSERT_TRUE(m.u_rms_a && m.u_peak_a);
  EXPECT_DOUBLE_EQ(*m.u_rms_a, 3.0);
  EXPECT_DOUBLE_EQ(*m.u_peak_a, 3.0);
  sa::ControllerMetrics c = m;
  // Baseline steady RMS 1/sqrt(2): 10 % reached in period 5 (0.0625 < 0.1), 1 % in period 8.
  sa::set_periods_to_fraction(c, 1 / std::sqrt(2.0));
  EXPECT_EQ(c.periods_to_10pct, 5);
  EXPECT_EQ(c.periods_to_1pct, 8);
  sa::set_periods_to_fraction(c, 1e-6 / std::sqrt(2.0));
  EXPECT_FALSE(c.periods_to_10pct.has_value());
}

TEST(Metrics, PeriodsBelowMustStayBelowToTheEnd) {
  const std::vector<double> rms{5, 0.5, 2, 0.5, 0.4};
  EXPECT_EQ(sa::periods_below(rms, 1.0), 4);  // period 2 dips but period 3 comes back
  EXPECT_EQ(sa::periods_below(rms, 10.0), 1);
  EXPECT_EQ(sa::periods_below(rms, 0.45), 5);
  EXPECT_EQ(sa::periods_below(rms, 0.4), std::nullopt);  // the last one is not below
  EXPECT_EQ(sa::periods_below(std::vector<double>{1, std::nan("")}, 2.0), std::nullopt);
}

TEST(Metrics, RepeatableSplitSeparatesThePeriodicPart) {
  const double fs = 1e3;
  const auto g = sa::record_geometry(fs, 0.05);  // 50 samples
  std::vector<double> x(200);
  for (int k = 0; k < 200; ++k) {
    const int p = k % 50;
    const double rep = std::sin(2 * kPi * p / 50.0) + 0.25 * (p == 7);
    const double sign = (k / 50) % 2 ? -1.0 : 1.0;
    x[k] = rep + sign * 0.1 * std::cos(2 * kPi * 3 * p / 50.0);
  }
  const auto s = sa::repeatable_split(x, {0, 200}, g);
  EXPECT_EQ(s.windows, 4);
  // The alternating part averages out over an even number of windows; its RMS is 0.1/sqrt(2).
  EXPECT_NEAR(s.nrpe_3sigma, 3 * 0.1 / std::sqrt(2.0), 1e-14);
  const double rpe_max = std::sin(2 * kPi * 7 / 50.0) + 0.25;
  EXPECT_NEAR(s.rpe_peak_to_peak, rpe_max - std::sin(2 * kPi * 37 / 50.0), 1e-14);
  try {
    (void)sa::repeatable_split(x, {0, 120}, g);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "synchronous averaging needs a whole number of repeat windows of 50 samples, "
                 "got 120");
  }
}

TEST(Metrics, WelchOfASinusoidIntegratesToItsPower) {
  const double fs = 1024;
  const double a = 1.7;
  // Bin 32 of a 256-sample segment: every segment holds whole cycles.
  const auto x = signal(4096, fs, [&](double t) { return a * std::sin(2 * kPi * 128 * t); });
  const auto psd = sa::welch_psd(x, fs, 256);
  ASSERT_EQ(psd.frequency_hz.size(), 129u);
  double power = 0;
  for (double d : psd.density) power += d * (fs / 256);
  // Parseval over a Hann-windowed whole number of cycles: exact up to rounding.
  EXPECT_NEAR(power, a * a / 2, 1e-12);
  EXPECT_EQ(psd.frequency_hz[32], 128.0);
  EXPECT_GT(psd.density[32], 1e6 * psd.density[60]);
}

TEST(Metrics, WelchMatchesScipy) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, 1);
  std::vector<double> x(3000);
  for (std::size_t k = 0; k < x.size(); ++k) {
    x[k] = 0.5 + std::sin(0.05 * static_cast<double>(k)) + 0.2 * noise(rng);
  }
  const auto dir =
      std::filesystem::temp_directory_path() / ("smlc_test_welch_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "x.txt");
    f.precision(17);
    for (double v : x) f << v << "\n";
  }
  const std::string cmd =
      "/usr/bin/python3 -c \"import numpy as np, scipy.signal as s; x=np.loadtxt('" +
      (dir / "x.txt").string() + "'); f,p=s.welch(x, fs=2000.0, nperseg=500); np.savetxt('" +
      (dir / "p.txt").string() + "', p, fmt='%.17g')\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(dir / "p.txt");
  std::vector<double> ref;
  for (double v; in >> v;) ref.push_back(v);
  const auto psd = sa::welch_psd(x, 2000.0, 500);
  ASSERT_EQ(psd.density.size(), ref.size());
  for (std::size_t i = 0; i < ref.size(); ++i) {
    // Different FFT implementations (kissfft vs pocketfft): agreement to rounding, 1e-9 relative
    // of the largest bin is far above the ~1e-14 expected and far below any scaling error.
    EXPECT_NEAR(psd.density[i], ref[i], 1e-9 * ref[1]) << "bin " << i;
  }
  std::filesystem::remove_all(dir);
}

TEST(Metrics, FrequencyKeysArePlainDecimals) {
  EXPECT_EQ(sa::frequency_key(0.0), "0");
  EXPECT_EQ(sa::frequency_key(60.0), "60");
  EXPECT_EQ(sa::frequency_key(7.5), "7.5");
  EXPECT_EQ(sa::frequency_key(0.1), "0.1");
  EXPECT_EQ(sa::frequency_key(1e6), "1000000");
}

}  // namespace

namespace {
TEST(Metrics, StreamedBlocksGiveTheSameMetricsAsOneBlock) {
  const double fs = 100e3;
  const auto g = sa::record_geometry(fs, 1.0 / 60.0);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, 0.1);
  std::vector<double> e(23456), u(23456);
  for (std::size_t k = 0; k < e.size(); ++k) {
    const double t = static_cast<double>(k) / fs;
    e[k] = std::exp(-t * 10) * std::sin(2 * kPi * 60 * t) + noise(rng);
    u[k] = std::cos(2 * kPi * 120 * t);
  }
  const std::vector<double> h{60, 120};
  const auto whole = sa::compute_metrics(e, u, g, h);
  sa::MetricsAccumulator acc(g, static_cast<std::int64_t>(e.size()), h);
  for (std::size_t k = 0; k < e.size(); k += 1000) {
    const std::size_t len = std::min<std::size_t>(1000, e.size() - k);
    acc.add(std::span(e).subspan(k, len), std::span(u).subspan(k, len));
  }
  const auto streamed = acc.finish();
  EXPECT_EQ(streamed.period_rms_um, whole.period_rms_um);  // same arithmetic, same order
  EXPECT_EQ(streamed.steady_rms_um, whole.steady_rms_um);
  EXPECT_EQ(streamed.harmonics_um, whole.harmonics_um);
  EXPECT_EQ(streamed.nrpe_3sigma_um, whole.nrpe_3sigma_um);
  EXPECT_EQ(whole.steady_begin, 15000);
  EXPECT_EQ(whole.period_rms_um.size(), 14u);  // 23456 / 1666.67
  // A record that stopped at 12000 samples (divergence) keeps no steady window of its own.
  sa::MetricsAccumulator cut(g, static_cast<std::int64_t>(e.size()), h);
  cut.add(std::span(e).first(12000), std::span(u).first(12000));
  const auto m = cut.finish();
  EXPECT_EQ(m.period_rms_um.size(), 7u);
  EXPECT_FALSE(m.steady_rms_um.has_value());
}

// The streamed per-period and window metrics against their definitions written out here, one
// sample at a time in record order (the accumulator runs each statistic over its own stretch of
// a block; the operations and their order are the same, so the bits are): blocks of uneven
// sizes that split periods and windows anywhere, and the harmonics' phase table against
// std::cos and std::sin of each sample's phase.
TEST(Metrics, StreamedStatisticsAreTheirDefinitionsBitForBit) {
  const double fs = 100e3;
  const auto g = sa::record_geometry(fs, 1.0 / 60.0);  // P = 5000, Q = 3
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0, 0.2);
  const std::int64_t n = 31234;
  std::vector<double> e(n), u(n);
  for (std::int64_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    e[k] = std::sin(2 * kPi * 60 * t) + 0.2 * std::cos(2 * kPi * 240 * t) + noise(rng);
    u[k] = noise(rng) - 0.5 * std::sin(2 * kPi * 120 * t);
  }
  const std::vector<double> h{60, 120, 240};
  sa::MetricsAccumulator acc(g, n, h);
  const std::size_t sizes[] = {1, 7, 1666, 1, 5000, 333, 4999, 2};
  std::int64_t k = 0;
  for (std::size_t b = 0; k < n; ++b) {
    const std::size_t len = std::min<std::size_t>(sizes[b % std::size(sizes)], n - k);
    acc.add(std::span(e).subspan(k, len), std::span(u).subspan(k, len));
    k += static_cast<std::int64_t>(len);
  }
  const auto m = acc.finish();

  // Per period j: samples [period_start(j), period_start(j + 1)).
  std::vector<double> rms, p2p;
  for (std::int64_t j = 0; sa::period_start(g, j + 1) <= n; ++j) {
    const std::int64_t a = sa::period_start(g, j), z = sa::period_start(g, j + 1);
    double sq = 0, lo = e[a], hi = e[a];
    for (std::int64_t i = a; i < z; ++i) {
      sq += e[i] * e[i];
      lo = std::min(lo, e[i]);
      hi = std::max(hi, e[i]);
    }
    rms.push_back(std::sqrt(sq / static_cast<double>(z - a)));
    p2p.push_back(hi - lo);
  }
  EXPECT_EQ(m.period_rms_um, rms);
  EXPECT_EQ(m.period_peak_to_peak_um, p2p);
  double peak = 0;
  for (const double x : u) peak = std::max(peak, std::abs(x));
  EXPECT_EQ(m.u_peak_a, peak);

  // The RPE: per-phase sums over the averaging window's whole windows, / the window count.
  const sa::SampleRange avg = sa::averaging_window(g, n);
  ASSERT_GT(avg.size(), 0);
  std::vector<double> sum(static_cast<std::size_t>(g.window_samples), 0.0);
  for (std::int64_t i = avg.begin; i < avg.end; ++i) {
    sum[static_cast<std::size_t>((i - avg.begin) % g.window_samples)] += e[i];
  }
  const double windows = static_cast<double>(avg.size() / g.window_samples);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double s : sum) {
    lo = std::min(lo, s / windows);
    hi = std::max(hi, s / windows);
  }
  EXPECT_EQ(m.rpe_peak_to_peak_um, hi - lo);

  // The harmonics: the projection on cos and sin of 2 pi ((h k Q) mod P) / P over the steady
  // window's samples, each computed here by libm per sample. harmonic_amplitude() counts k
  // from the record's start; the accumulator from the first sample it held (the earlier of
  // the two windows, metrics.cpp), another phase origin and so other rounding.
  const sa::SampleRange st = sa::steady_window(g, n);
  const std::int64_t held_from = std::min(st.begin, avg.begin);
  const auto p = static_cast<std::uint64_t>(g.window_samples);
  const auto projection = [&](double f, std::int64_t origin) {
    const auto order = static_cast<std::uint64_t>(std::llround(f * g.period_s));
    double re = 0, im = 0;
    for (std::int64_t i = st.begin; i < st.end; ++i) {
      const std::uint64_t r = order * static_cast<std::uint64_t>(g.window_periods) *
                              static_cast<std::uint64_t>(i - origin) % p;
      const double angle = 2.0 * kPi * static_cast<double>(r) * (1.0 / static_cast<double>(p));
      re += e[i] * std::cos(angle);
      im += e[i] * std::sin(angle);
    }
    return 2.0 / static_cast<double>(st.size()) * std::hypot(re, im);
  };
  for (const double f : h) {
    EXPECT_EQ(m.harmonics_um.at(f), projection(f, held_from)) << f << " Hz";
    EXPECT_EQ(sa::harmonic_amplitude(e, st, g, f), projection(f, 0)) << f << " Hz";
  }
}

// Issue 17: the metrics stream in memory bounded by their windows, not by the record: a record
// 100 times longer holds the same number of values.
TEST(Metrics, HeldValuesDoNotGrowWithTheRecord) {
  const auto g = sa::record_geometry(100e3, 1.0 / 60.0);
  const std::vector<double> h{60};
  const auto held = [&](std::int64_t n) {
    sa::MetricsAccumulator acc(g, n, h, sa::default_segment_samples(g));
    std::vector<double> e(1000, 0.5), u(1000, 0.1);
    for (std::int64_t k = 0; k < n; k += 1000) {
      const auto len = static_cast<std::size_t>(std::min<std::int64_t>(1000, n - k));
      acc.add(std::span(e).first(len), std::span(u).first(len));
    }
    EXPECT_TRUE(acc.psd().has_value());
    // The per-period metrics (two values a period) are the only part that grows.
    return acc.held_values() - 2 * static_cast<std::size_t>(acc.finish().period_rms_um.size());
  };
  EXPECT_EQ(held(100'000), held(10'000'000));
}

// The streamed spectrum is welch_psd() on the record's last averaging-window length, bit for
// bit; the RPE is the two-pass one bit for bit, the NRPE (Welford's update per phase instead of
// a second pass) to rounding.
TEST(Metrics, StreamedSpectrumAndSplitMatchTheTwoPassForms) {
  const double fs = 100e3;
  const auto g = sa::record_geometry(fs, 1.0 / 60.0);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 0.1);
  const std::size_t n = 40000;
  std::vector<double> e(n), u(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / fs;
    e[k] = 3.0 + std::sin(2 * kPi * 60 * t) + 0.3 * std::sin(2 * kPi * 180 * t) + noise(rng);
  }
  const std::int64_t seg = sa::default_segment_samples(g);
  sa::MetricsAccumulator acc(g, static_cast<std::int64_t>(n), {60, 180}, seg);
  for (std::size_t k = 0; k < n; k += 777) {
    const std::size_t len = std::min<std::size_t>(777, n - k);
    acc.add(std::span(e).subspan(k, len), std::span(u).subspan(k, len));
  }
  const sa::SampleRange avg = sa::averaging_window(g, static_cast<std::int64_t>(n));
  const auto psd = acc.psd();
  ASSERT_TRUE(psd.has_value());
  const auto whole =
      sa::welch_psd(std::span(e).last(static_cast<std::size_t>(avg.size())), fs, seg);
  EXPECT_EQ(psd->density, whole.density);
  EXPECT_EQ(psd->frequency_hz, whole.frequency_hz);
  const auto m = acc.finish();
  const auto split = sa::repeatable_split(e, avg, g);
  EXPECT_EQ(*m.rpe_peak_to_peak_um, split.rpe_peak_to_peak);
  // Two backward-stable evaluations of one variance (a mean of 3 um removed per phase): they
  // differ by rounding, a few ulps of the sum of squares over 20000 samples.
  EXPECT_NEAR(*m.nrpe_3sigma_um, split.nrpe_3sigma, 1e-12 * split.nrpe_3sigma);
  // Streamed in blocks, the Welch accumulator is welch_psd() itself.
  sa::WelchAccumulator w(static_cast<std::int64_t>(n), fs, 1000);
  for (std::size_t k = 0; k < n; k += 333)
    w.add(std::span(e).subspan(k, std::min<std::size_t>(333, n - k)));
  EXPECT_EQ(w.finish().density, sa::welch_psd(e, fs, 1000).density);
  EXPECT_LE(w.held_samples(), 1000u);
}

}  // namespace
