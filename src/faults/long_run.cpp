// The long run of issue 7: 1e9 samples (1e4 s at 100 kHz) of the SMLC on the VCM under d1 and
// measurement noise, on the fastest path (the simulator's run_block over the kernel and the
// DiscreteLtiStepper, the disturbance and noise generated block by block, nothing recorded):
// phase drift, coefficient drift, memory. And the cost of leakage.
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include "rig.hpp"
#include "smlc/faults/faults.hpp"
#include "smlc/kernel/phase_clock.hpp"

namespace smlc::faults {
namespace {

using namespace detail;

__extension__ typedef unsigned __int128 u128;

// Resident set size of this process, kB (Linux /proc); -1 when unavailable.
long rss_kb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// Measurement noise of the long run, um (standard deviation): 10 nm, a position-error noise of
// the order of a disk drive's, which drives the coefficients without drowning the disturbance.
constexpr double kNoiseUm = 0.01;

}  // namespace

FaultRow long_run(std::int64_t samples) {
  FaultRow row;
  row.id = "long_run";
  row.title = "Long run";
  row.command = "smlc faults --only long_run --long-run-samples " + fmt(double(samples));
  const StateSpace plant = vcm_plant();
  sim::ClosedLoop<Plant, Smlc> loop;
  (void)loop.plant.init(plant.A(), plant.B(), plant.C(), plant.D());
  (void)loop.controller.init(smlc_config(), kDt);
  loop.configure(sim::SensorConfig{}, sim::ActuatorConfig{}, 1, kDt);
  SignalGenerator dist(d1(), kFs, 1, "input_disturbance");
  SignalSpec noise_spec;
  noise_spec.noises.push_back({kNoiseUm, 2});
  SignalGenerator noise(noise_spec, kFs, 1, "measurement");
  constexpr std::int64_t kBlock = 1024;
  constexpr int kCheckpoints = 10;
  std::vector<double> d(kBlock), m(kBlock), e(kBlock);
  std::vector<std::vector<double>> c_at;  // coefficients at each checkpoint
  std::vector<double> rms_at;             // error RMS over each checkpoint interval
  std::vector<long> rss_at;
  const long rss_start = rss_kb();
  const auto t_start = std::chrono::steady_clock::now();
  std::int64_t k = 0;
  bool running = true;
  for (int cp = 1; cp <= kCheckpoints && running; ++cp) {
    const std::int64_t until = samples * cp / kCheckpoints;
    double sum2 = 0;
    const std::int64_t from = k;
    while (k < until) {
      const std::int64_t n = std::min(kBlock, until - k);
      dist.fill({d.data(), static_cast<std::size_t>(n)});
      noise.fill({m.data(), static_cast<std::size_t>(n)});
      sim::BlockOutputs out;
      out.e_um = e.data();
      const std::int64_t done = sim::run_block(loop, k, n, d.data(), m.data(), nullptr, out);
      for (std::int64_t i = 0; i < done; ++i) sum2 += e[i] * e[i];
      k += done;
      if (done < n) {
        running = false;
        break;
      }
    }
    rms_at.push_back(std::sqrt(sum2 / static_cast<double>(std::max<std::int64_t>(1, k - from))));
    auto c = loop.controller.coefficients();
    c_at.emplace_back(c.begin(), c.end());
    rss_at.push_back(rss_kb());
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  const double rate = static_cast<double>(k) / wall_s;

  // Phase: the controller's clock is rational (fs T = 5000/3): after k samples its residue is
  // exactly (3 k) mod 5000.
  const std::uint64_t expect_residue = (static_cast<std::uint64_t>(k) * 3u) % 5000u;
  const bool phase_exact =
      loop.controller.clock().is_rational() && loop.controller.clock().residue() == expect_residue;
  // After a run-time period change the clock runs in 64-bit fixed point: the same number of
  // samples at T = 1/61 s (dt/T = 61/1e5 exactly), compared with the exact phase in 128-bit
  // integers; the bound is k 2^-65 periods (the increment's rounding) + 2^-64 (the start).
  PhaseClock clock;
  (void)clock.init(kDt, kT);
  (void)clock.change_period(kDt, 1.0 / 61.0);
  for (std::int64_t i = 0; i < k; ++i) clock.advance();
  const u128 exact_num = (static_cast<u128>(k) * 61u) % 100000u;  // phase = exact_num / 1e5
  const u128 ideal = (exact_num << 64) / 100000u;                 // in units of 2^-64 period
  const std::uint64_t acc = clock.raw().acc;
  const std::uint64_t diff = acc - static_cast<std::uint64_t>(ideal);  // mod 2^64
  const double drift_periods =
      static_cast<double>(std::min(diff, std::uint64_t(0) - diff)) * 0x1.0p-64;
  const double drift_bound = static_cast<double>(k) * 0x1.0p-65 + 0x1.0p-64;
  const bool fixed_ok = drift_periods <= drift_bound;

  // Coefficient drift: spread of c around its mean over the checkpoints 2..10 (the first is
  // the convergence), first half (2-5) against second half (6-10). A random walk would grow
  // the spread like sqrt(t); a stable learning loop keeps it stationary.
  double spread1 = 0, spread2 = 0, mean_shift = 0, c_peak = 0;
  const std::size_t ncp = c_at.size();
  if (ncp == kCheckpoints) {
    const std::size_t nc = c_at[0].size();
    for (std::size_t i = 0; i < nc; ++i) {
      double m1 = 0, m2 = 0;
      for (std::size_t j = 1; j < 5; ++j) m1 += c_at[j][i] / 4;
      for (std::size_t j = 5; j < ncp; ++j) m2 += c_at[j][i] / 5;
      const double mall = (4 * m1 + 5 * m2) / 9;
      for (std::size_t j = 1; j < 5; ++j) spread1 = std::max(spread1, std::abs(c_at[j][i] - mall));
      for (std::size_t j = 5; j < ncp; ++j) {
        spread2 = std::max(spread2, std::abs(c_at[j][i] - mall));
      }
      mean_shift = std::max(mean_shift, std::abs(m2 - m1));
      c_peak = std::max(c_peak, std::abs(mall));
    }
  }
  const double rms_first = rms_at.size() > 1 ? rms_at[1] : 0;
  const double rms_last = rms_at.empty() ? 0 : rms_at.back();
  long rss_growth = 0;
  for (long r : rss_at) rss_growth = std::max(rss_growth, r - rss_at.front());
  // Criteria: the run completes (no divergence); the rational phase exact; the fixed-point
  // phase within its bound; the coefficient spread of the second half at most 2x the first
  // (a stationary spread estimated from 4-5 samples varies by well under 2x; a sqrt(t) random
  // walk would add ~1.4x per doubling of time and a drift far more) and the last interval's
  // error RMS within 10 % of the second's; memory flat: RSS growth after the first checkpoint
  // <= 256 kB (nothing is allocated in the loop; the margin is for the C library).
  row.pass = running && k == samples && phase_exact && fixed_ok && spread2 <= 2 * spread1 &&
             rms_last <= 1.1 * rms_first && rss_growth <= 256;
  row.injected = fmt(double(samples)) + " samples (" + fmt(double(samples) * kDt) +
                 " s at 100 kHz) of the SMLC under d1 + white measurement noise " + fmt(kNoiseUm) +
                 " um (std), no leakage; streamed, nothing recorded";
  row.pd = "- (no learned state to drift; its phase-free loop is the SMLC's with K_L = 0)";
  row.smlc = std::string("completed ") + fmt(double(k)) + " samples at " + fmt(rate / 1e6) +
             " M samples/s (" + fmt(wall_s) + " s); phase residue " +
             (phase_exact ? "exact" : "WRONG") + "; coefficient spread " + fmt(spread1) + " -> " +
             fmt(spread2) + " A (|c| " + fmt(c_peak) + " A, mean shift " + fmt(mean_shift) +
             " A); error RMS " + fmt(rms_first) + " -> " + fmt(rms_last) + " um; RSS " +
             std::to_string(rss_start) + " kB, growth " + std::to_string(rss_growth) + " kB";
  row.criterion =
      "rational phase exact ((3k) mod 5000); fixed-point phase after change_period "
      "within k 2^-65 + 2^-64 periods; c spread 2nd half <= 2 x 1st half; error RMS "
      "last <= 1.1 x second interval; RSS growth <= 256 kB";
  row.measured = "fixed-point phase error " + fmt(drift_periods) + " periods (bound " +
                 fmt(drift_bound) + "); c spread ratio " +
                 fmt(spread1 > 0 ? spread2 / spread1 : 0) + "; RMS ratio " +
                 fmt(rms_first > 0 ? rms_last / rms_first : 0) +
                 "; leakage: "
                 "not needed (see the leakage row for its cost)";
  row.values = {{"samples", double(k)},
                {"rate_samples_per_s", rate},
                {"wall_s", wall_s},
                {"phase_exact", phase_exact ? 1. : 0.},
                {"fixed_point_drift_periods", drift_periods},
                {"fixed_point_bound_periods", drift_bound},
                {"spread_first_a", spread1},
                {"spread_second_a", spread2},
                {"rms_first_um", rms_first},
                {"rms_last_um", rms_last},
                {"rss_growth_kb", double(rss_growth)}};
  return row;
}

FaultRow leakage_cost() {
  FaultRow row;
  row.id = "leakage";
  row.title = "Leakage: need and cost";
  row.command = "smlc faults --only leakage";
  const double sigmas[] = {0.0, 1.0, 10.0};
  std::vector<double> ratio;
  double pd_rms = 0;
  for (double sigma : sigmas) {
    SmlcConfig c = smlc_config();
    c.leakage_per_s = sigma;
    Bench b(vcm_plant(), d1(), pd_config(), c);
    b.run_to_period(60);
    const std::size_t e = b.smlc_stats.rms_um.size();
    pd_rms = mean(b.pd_stats.rms_um, e - 10, e);
    ratio.push_back(mean(b.smlc_stats.rms_um, e - 10, e) / pd_rms);
  }
  // Leakage sigma trades a residual repetitive error (the leaked part, ~sigma / learning rate)
  // for robustness to drift; the long run shows it is not needed here. Criterion: the cost is
  // measurable (sigma = 10 1/s leaves more error than none) and sigma = 1 1/s keeps the SMLC
  // inside its converged band (< 1 % of the PD).
  row.pass = ratio[2] > ratio[0] && ratio[1] < 0.01;
  row.injected = "coefficient leakage sigma = 0, 1, 10 1/s, 60 periods, no noise";
  row.pd = "RMS " + fmt(pd_rms) + " um";
  row.smlc = "steady RMS " + fmt(100 * ratio[0]) + " %, " + fmt(100 * ratio[1]) + " %, " +
             fmt(100 * ratio[2]) + " % of PD's";
  row.criterion =
      "sigma = 1 1/s: < 1 % of PD's; sigma = 10 1/s: more residual than none "
      "(the cost is real); need: none (long-run row: no drift without leakage)";
  row.measured = "SMLC/PD ratio " + fmt(ratio[0]) + " / " + fmt(ratio[1]) + " / " + fmt(ratio[2]);
  row.values = {
      {"ratio_sigma0", ratio[0]}, {"ratio_sigma1", ratio[1]}, {"ratio_sigma10", ratio[2]}};
  return row;
}

}  // namespace smlc::faults
