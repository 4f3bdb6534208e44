// The simulator's timing, disturbances and metrics against independent numpy / SciPy
// computations (tests/oracle/sim_oracle.py, run here): the IEEJ HDD plant discretised at the
// fast rate Ts/2 with its exact 10 us input delay against SciPy's expm-based ZOH; a multirate
// loop (PID at Ts, plant input and force noise at Ts/2, runout harmonics, a sector table,
// flutter and white noise at the sensor) against a per-sample numpy loop; the repeatable /
// non-repeatable split against numpy; the flutter generator's spectrum against the filters'
// theoretical spectrum (a statistical test). Fails (does not skip) without python3-scipy.
#include <numbers>

#include "oracle/oracle_common.hpp"
#include "smlc/analysis/metrics.hpp"
#include "smlc/disturbance/disturbance.hpp"
#include "smlc/sim/simulation.hpp"

using namespace oracle;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTs = 60.0 / 7200.0 / 220.0;  // IEEJ: 220 sectors at 7200 rpm
constexpr double kFs = 1.0 / kTs;

// The IEEJ benchmark's plant (../shared/docs/IEEJ.md), output in tracks, input in A; `modes`
// selects which of the seven (0-based).
StateSpace ieej_plant(const std::vector<int>& modes) {
  const double fn[] = {90, 4100, 8200, 12300, 16400, 3000, 5000};
  const double zeta[] = {0.5, 0.02, 0.02, 0.02, 0.02, 0.005, 0.001};
  const double g[] = {1, -1, 1, -1, 1, 0.01, 0.03};
  const double kp = 0.9512 / 1e-3 / 2.54e-7;
  const auto n = static_cast<Eigen::Index>(2 * modes.size());
  Matrix a = Matrix::Zero(n, n), b = Matrix::Zero(n, 1), c = Matrix::Zero(1, n);
  for (std::size_t i = 0; i < modes.size(); ++i) {
    const int m = modes[i];
    const double w = 2 * kPi * fn[m];
    const auto j = static_cast<Eigen::Index>(2 * i);
    a(j, j + 1) = 1;
    a(j + 1, j) = -w * w;
    a(j + 1, j + 1) = -2 * zeta[m] * w;
    b(j + 1, 0) = g[m] * kp;
    c(0, j) = 1;
  }
  return StateSpace(a, b, c, Matrix::Zero(1, 1));
}

json ask(const json& req, const std::string& tag) {
  const auto dir = exchange_dir(tag);
  const auto in = dir / "request.json";
  const auto out = dir / "answer.json";
  std::ofstream(in) << req.dump();
  const std::string script = std::string(SMLC_SOURCE_DIR) + "/tests/oracle/sim_oracle.py";
  const auto [rc, log] = run("/usr/bin/python3 " + script + " " + in.string() + " " + out.string());
  EXPECT_EQ(rc, 0) << "sim oracle failed (install python3-scipy with scripts/setup.sh): " << log;
  json a = rc == 0 ? read_json(out) : json::object();
  std::filesystem::remove_all(dir);
  return a;
}

// The multirate loop of the oracle: the IEEJ baseline PID at Ts, written as the PD-surface
// controller: C(z) = (72 z^2 - 141.95 z + 70) / (1665 (z^2 - z)) is
// K (fs (1 - z^-1) + Lambda + Gamma dt / (1 - z^-1)) with K fs = 70/1665, K Lambda = 1.95/1665,
// K Gamma dt = 0.05/1665.
smlc::PidConfig ieej_pid() {
  smlc::PidConfig p;
  p.K = 70.0 / 1665.0 / kFs;
  p.Lambda = 1.95 / 70.0 * kFs;
  p.Gamma = 0.05 / 70.0 * kFs * kFs;
  return p;
}

}  // namespace

TEST(SimOracle, FastRatePlantWithTheExactDelayMatchesScipyExpmZoh) {
  const StateSpace p = ieej_plant({0, 1, 2, 3, 4, 5, 6});
  const double h = kTs / 2, td = 10e-6;
  const StateSpace d = smlc::c2d_with_input_delay(p, h, td);
  const int n = p.nstates();
  ASSERT_EQ(d.nstates(), n + 1);  // one stored input: Td < Ts/2
  json req;
  req["plant"] = {{"A", mat_json(p.A())}, {"B", mat_json(p.B())}, {"h", h}, {"delay_s", td}};
  const json a = ask(req, "sim-plant");
  ASSERT_TRUE(a.contains("plant"));
  const auto phi = a["plant"]["phi"].get<std::vector<std::vector<double>>>();
  const auto g0 = a["plant"]["g0"].get<std::vector<double>>();
  const auto g1 = a["plant"]["g1"].get<std::vector<double>>();
  // Relative to each block's largest entry: both are scaling-and-squaring Pade matrix
  // exponentials of the same [[A B],[0 0]] t (||A h|| ~ 2), accurate to ~1e-14 of the norm;
  // 1e-11 leaves room for the different squaring counts, not for a wrong split of the delay
  // (Gamma_0 and Gamma_1 change by O(1) relative when tau is off by 1 %).
  double phi_max = 0, g0_max = 0, g1_max = 0, ephi = 0, eg0 = 0, eg1 = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      phi_max = std::max(phi_max, std::abs(phi[i][j]));
      ephi = std::max(ephi, std::abs(d.A()(i, j) - phi[i][j]));
    }
    g0_max = std::max(g0_max, std::abs(g0[i]));
    g1_max = std::max(g1_max, std::abs(g1[i]));
    eg0 = std::max(eg0, std::abs(d.B()(i, 0) - g0[i]));  // u[k] acts through B
    eg1 = std::max(eg1, std::abs(d.A()(i, n) - g1[i]));  // u[k-1], the stored input
  }
  EXPECT_LT(ephi / phi_max, 1e-11);
  EXPECT_LT(eg0 / g0_max, 1e-11);
  EXPECT_LT(eg1 / g1_max, 1e-11);
  EXPECT_EQ(d.B()(n, 0), 1.0);  // the stored input takes u[k]
  std::cout << "[oracle] exact-delay ZOH at Ts/2 vs scipy expm: Phi " << ephi / phi_max
            << ", Gamma0 " << eg0 / g0_max << ", Gamma1 " << eg1 / g1_max << " relative\n";
}

namespace {

struct LoopCase {
  smlc::sim::SimulationSpec spec;
  std::vector<double> pes;
  std::vector<double> meas, d, fast;
};

// The multirate loop: M = 2, the plant's rigid-body mode and its two minor modes (the PID
// alone, without the benchmark's notches, is stable on them), the exact 10 us delay.
LoopCase run_loop(std::int64_t ticks) {
  LoopCase c;
  smlc::sim::SimulationSpec& s = c.spec;
  const int m = 2;
  const StateSpace cont = ieej_plant({0, 5, 6});
  s.plant.discrete = smlc::c2d_with_input_delay(cont, kTs / m, 10e-6);
  s.plant.substeps = m;
  s.sample_rate_hz = kFs;
  s.ticks = ticks;
  smlc::CompositeSinusoid rro;
  rro.f0_hz = 120;
  rro.harmonics = {{1, 0.15, 0.3}, {2, 0.03, 1.1}, {3, 0.006, -2.0}};
  s.measurement.sinusoids.push_back(rro);
  smlc::SectorTable table;
  for (int j = 0; j < 220; ++j) table.values.push_back(0.01 * std::sin(0.37 * j * j));
  s.measurement.sector_tables.push_back(table);
  smlc::ShapedNoise flutter;
  flutter.filters = {{750, 0.01, 0.09, 16}, {3000, 0.002, 0.06, 17}, {5000, 0.002, 0.12, 18}};
  s.measurement.shaped.push_back(flutter);
  s.measurement.noises.push_back({0.015, smlc::sim::kMeasurementNoiseStream});
  s.fast_input.noises.push_back({1.414e-4, smlc::sim::kInputNoiseStream});
  smlc::sim::ControllerSpec pid;
  pid.name = "pd_ieej";
  pid.pid = ieej_pid();
  s.controllers.push_back(pid);
  s.record.e = true;
  s.seed = 11;
  s.on_block = [&](const smlc::sim::BlockView& v) {
    c.pes.insert(c.pes.end(), v.pes_um.begin(), v.pes_um.end());
  };
  // The same sequences the simulator draws, for the numpy loop.
  smlc::SignalGenerator gm(s.measurement, kFs, s.seed, "measurement");
  smlc::SignalGenerator gf(s.fast_input, kFs * m, s.seed, "fast_input");
  c.meas.resize(static_cast<std::size_t>(ticks));
  c.d.assign(static_cast<std::size_t>(ticks), 0.0);
  c.fast.resize(static_cast<std::size_t>(ticks * m));
  gm.fill(c.meas);
  gf.fill(c.fast);
  (void)smlc::sim::simulate(s);
  return c;
}

}  // namespace

TEST(SimOracle, MultirateLoopWithTheExactDelayGivesTheNumpyLoopsPes) {
  const std::int64_t ticks = 3000;
  const LoopCase c = run_loop(ticks);
  ASSERT_EQ(static_cast<std::int64_t>(c.pes.size()), ticks);
  const StateSpace cont = ieej_plant({0, 5, 6});
  const smlc::PidConfig pid = ieej_pid();
  json req;
  req["loop"] = {{"A", mat_json(cont.A())},
                 {"B", mat_json(cont.B())},
                 {"C", mat_json(cont.C())},
                 {"fs", kFs},
                 {"M", 2},
                 {"delay_s", 10e-6},
                 {"K", pid.K},
                 {"Lambda", pid.Lambda},
                 {"Gamma", pid.Gamma},
                 {"meas", c.meas},
                 {"d", c.d},
                 {"fast", c.fast},
                 {"ticks", ticks}};
  const json a = ask(req, "sim-loop");
  ASSERT_TRUE(a.contains("loop"));
  const auto np = a["loop"].get<std::vector<double>>();
  ASSERT_EQ(np.size(), c.pes.size());
  double peak = 0, err = 0;
  for (std::size_t k = 0; k < np.size(); ++k) {
    peak = std::max(peak, std::abs(np[k]));
    err = std::max(err, std::abs(np[k] - c.pes[k]));
  }
  // 1e-9 of the peak PES (the bound): the two differ only in the rounding of the
  // matrix exponential (~1e-14) and of the state update's summation order (the simulator's
  // modal stepper), carried through 6000 plant steps of a stable loop.
  EXPECT_LT(err / peak, 1e-9) << "max |PES difference| " << err << " of peak " << peak;
  EXPECT_GT(peak, 0.05);  // the runout (0.15 track at 1x), partly rejected, is in the PES
  std::cout << "[oracle] multirate loop PES vs numpy: max difference " << err / peak
            << " of the peak " << peak << " track\n";
}

TEST(SimOracle, RepeatableSplitOfASimulatedPesMatchesNumpy) {
  const LoopCase c = run_loop(3000);
  const std::int64_t discard = 264;  // 10 ms at 26.4 kHz (IEEJ's protocol)
  const auto ours = smlc::analysis::repeatable_metrics(c.pes, 220, discard);
  ASSERT_TRUE(ours.has_value());
  json req;
  req["repeatable"] = {{"pes", c.pes}, {"sectors", 220}, {"discard", discard}};
  const json a = ask(req, "sim-rep");
  ASSERT_TRUE(a.contains("repeatable"));
  const json& r = a["repeatable"];
  EXPECT_EQ(ours->revolutions, r["revolutions"].get<std::int64_t>());
  const auto rpe = r["rpe"].get<std::vector<double>>();
  ASSERT_EQ(rpe.size(), ours->rpe.size());
  // Welford's streamed update against numpy's two passes: a few ulp of the O(0.2 track)
  // values; 1e-12 relative covers the 12-revolution sums with margin.
  double scale = 0;
  for (double v : rpe) scale = std::max(scale, std::abs(v));
  for (std::size_t j = 0; j < rpe.size(); ++j) EXPECT_NEAR(ours->rpe[j], rpe[j], 1e-12 * scale);
  EXPECT_NEAR(ours->rpe_pp, r["rpe_pp"].get<double>(), 1e-12 * ours->rpe_pp);
  EXPECT_NEAR(ours->nrpe_3sigma, r["nrpe_3sigma"].get<double>(), 1e-12 * ours->nrpe_3sigma);
  EXPECT_NEAR(ours->pes_3sigma, r["pes_3sigma"].get<double>(), 1e-12 * ours->pes_3sigma);
  std::cout << "[oracle] RPEpp " << ours->rpe_pp << ", NRPE 3 sigma " << ours->nrpe_3sigma
            << ", PES 3 sigma " << ours->pes_3sigma << " track over " << ours->revolutions
            << " revolutions\n";
}

TEST(SimOracle, FlutterSpectrumMatchesTheFiltersTheoreticalSpectrum) {
  // The IEEJ flutter: nine resonances at the PES rate.
  smlc::ShapedNoise sh;
  const double f[] = {750, 780, 900, 1020, 1080, 1230, 1800, 3000, 5000};
  const double z[] = {.01, .01, .01, .01, .005, .01, .005, .002, .002};
  const double g[] = {.09, .17, .20, .17, .06, .09, .06, .06, .12};
  for (int i = 0; i < 9; ++i) {
    sh.filters.push_back({f[i], z[i], g[i], static_cast<std::uint64_t>(16 + i)});
  }
  smlc::SignalSpec spec;
  spec.shaped.push_back(sh);
  smlc::SignalGenerator gen(spec, kFs, 2024);
  // The filters start at rest: drop 2^15 samples (the slowest decays by e^-47 over them).
  const std::int64_t skip = 1 << 15, n = 1 << 22, len = 4096;
  std::vector<double> x(static_cast<std::size_t>(skip));
  gen.fill(x);
  x.resize(static_cast<std::size_t>(n));
  gen.fill(x);
  // 16 independent chunks of 2^18 samples, each its own Welch estimate (K = 127 segments).
  const int chunks = 16;
  const std::int64_t chunk = n / chunks;
  std::vector<smlc::analysis::Psd> psd;
  for (int c = 0; c < chunks; ++c) {
    psd.push_back(smlc::analysis::welch_psd(
        std::span<const double>(x).subspan(static_cast<std::size_t>(c * chunk),
                                           static_cast<std::size_t>(chunk)),
        kFs, len));
  }
  json req;
  req["flutter"] = {{"fs", kFs},
                    {"nperseg", len},
                    {"impulse_samples", 1 << 16},
                    {"frequencies_hz", std::vector<double>(f, f + 9)},
                    {"damping", std::vector<double>(z, z + 9)},
                    {"gains", std::vector<double>(g, g + 9)}};
  const json a = ask(req, "sim-flutter");
  ASSERT_TRUE(a.contains("flutter"));
  const auto expected = a["flutter"].get<std::vector<double>>();
  ASSERT_EQ(expected.size(), psd[0].density.size());
  // Statistic: in bands of B = 64 bins (412 Hz), r_c = sum(estimate of chunk c) /
  // sum(expected), expected = the exact mean of the Welch estimate (the window-weighted
  // autocorrelation of the discretised filters, sim_oracle.py; the lowest 8 bins, where the
  // estimator's removal of each segment's mean matters, are left out). Under the hypothesis
  // that the generator is right, the r_c are independent with mean 1, each an average of
  // 127 x 64 correlated chi-square bins, so close to normal; t = (mean r - 1) / (s / sqrt 16)
  // follows Student's t with 15 degrees of freedom, whatever the correlation between bins
  // and segments. |t| < 8 in each of the 31 bands: P(|t_15| > 8) = 8.6e-7, so a false
  // failure with probability below 31 x 8.6e-7 = 2.7e-5 per seed (the seed is fixed: the
  // test is deterministic).
  const std::int64_t band = 64;
  double worst = 0;
  int bands = 0;
  int detects_5pct_gain_error = 0;
  for (std::int64_t b0 = 8; b0 + band <= len / 2; b0 += band) {
    double se = 0;
    for (std::int64_t b = b0; b < b0 + band; ++b) se += expected[static_cast<std::size_t>(b)];
    std::vector<double> r(chunks);
    double mean = 0;
    for (int c = 0; c < chunks; ++c) {
      double sp = 0;
      for (std::int64_t b = b0; b < b0 + band; ++b) {
        sp += psd[static_cast<std::size_t>(c)].density[static_cast<std::size_t>(b)];
      }
      r[static_cast<std::size_t>(c)] = sp / se;
      mean += sp / se / chunks;
    }
    double ss = 0;
    for (double v : r) ss += (v - mean) * (v - mean);
    const double stderr_mean = std::sqrt(ss / (chunks - 1) / chunks);
    const double t = (mean - 1.0) / stderr_mean;
    EXPECT_LT(std::abs(t), 8.0) << "band from " << psd[0].frequency_hz[b0] << " Hz: mean ratio "
                                << mean << " +- " << stderr_mean;
    worst = std::max(worst, std::abs(t));
    // The test's power: against the spectrum of gains 5 % too large (10.25 % more power)
    // most bands fail (bands holding a sharp resonance scatter more).
    if (std::abs((mean / 1.1025 - 1.0) / (stderr_mean / 1.1025)) > 8.0) {
      ++detects_5pct_gain_error;
    }
    ++bands;
  }
  EXPECT_EQ(bands, 31);
  EXPECT_GT(detects_5pct_gain_error, bands / 2);
  double var = 0;
  for (double v : x) var += v * v;
  std::cout << "[oracle] flutter PSD vs theory: worst band |t| = " << worst << " over " << bands
            << " bands; std " << std::sqrt(var / static_cast<double>(n))
            << " track (IEEJ: about 0.017)\n";
}
