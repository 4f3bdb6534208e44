// The long run of issue 7: 1e9 samples (1e4 s at 100 kHz) of the SMLC on the VCM under d1 and
// measurement noise, on the fastest path (the simulator's run_block over the kernel and the
// plant stepper the simulator uses, the disturbance and noise generated block by block, nothing
// recorded): phase drift, coefficient drift, memory. And the cost of leakage.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include "rig.hpp"
#include "smlc/faults/faults.hpp"
#include "smlc/kernel/phase_clock.hpp"
#include "smlc/sim/simulation.hpp"

namespace smlc::faults {
namespace {

using namespace detail;

__extension__ typedef unsigned __int128 u128;

// Resident set size of this process, kB (Linux /proc/self/statm, resident pages); -1 when
// unavailable. Read with open/read into a stack buffer: no heap allocation, so the measurement
// itself cannot grow the heap (under AddressSanitizer every freed block sits in a quarantine,
// and a std::ifstream per call made the RSS climb by itself).
long rss_kb() {
  const int fd = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char buf[128];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return -1;
  buf[n] = '\0';
  long size_pages = 0, resident_pages = 0;
  if (std::sscanf(buf, "%ld %ld", &size_pages, &resident_pages) != 2) return -1;
  return resident_pages * (::sysconf(_SC_PAGESIZE) / 1024);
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
  (void)sim::init_lti_plant(loop.plant, plant);
  (void)loop.controller.init(smlc_config(), kDt);
  loop.configure(sim::SensorConfig{}, sim::ActuatorConfig{}, 1, kDt);
  SignalGenerator dist(d1(), kFs, 1, "input_disturbance");
  SignalSpec noise_spec;
  noise_spec.noises.push_back({kNoiseUm, 2});
  SignalGenerator noise(noise_spec, kFs, 1, "measurement");
  constexpr std::int64_t kBlock = 1024;
  // 400 checkpoints: the drift test below pools the coefficients' spread over them, and its
  // power comes from the number of checkpoints, not from the length of the run (40 gave a
  // variance ratio whose own 1-sigma scatter was ~0.5 with 25 correlated coefficients).
  constexpr int kCheckpoints = 400;
  constexpr std::size_t kConverged = 40;  // the first 10 % of the run cover the convergence
  std::vector<double> d(kBlock), m(kBlock), e(kBlock);
  // The coefficients at each checkpoint, preallocated: the loop allocates nothing.
  const std::size_t nc = loop.controller.coefficients().size();
  std::vector<std::vector<double>> c_at(kCheckpoints, std::vector<double>(nc));
  std::vector<double> rms_at;  // error RMS over each checkpoint interval
  std::vector<long> rss_at;
  rms_at.reserve(kCheckpoints);
  rss_at.reserve(kCheckpoints);
  const long rss_start = rss_kb();
  const auto t_start = std::chrono::steady_clock::now();
  std::int64_t k = 0;
  std::size_t ncp_done = 0;  // checkpoints completed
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
    std::copy(c.begin(), c.end(), c_at[ncp_done].begin());
    ++ncp_done;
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
  // (Against the decimal 61/1e5 the doubles' own rounding adds up to k (dt/T) 2^-52.)
  PhaseClock clock;
  (void)clock.init(kDt, kT);
  (void)clock.change_period(kDt, 1.0 / 61.0);  // dt / T = 61/1e5 up to the doubles' rounding
  for (std::int64_t i = 0; i < k; ++i) clock.advance();
  // The exact phase of the double-valued dt and T (those the clock was given): with
  // dt = m1 2^a and T = m2 2^b (53-bit integers m), k dt / T = k m1 / (m2 2^(b-a)).
  int a = 0, b = 0;
  const auto m1 = static_cast<u128>(std::ldexp(std::frexp(kDt, &a), 53));
  const double t61 = 1.0 / 61.0;
  const auto m2 = static_cast<u128>(std::ldexp(std::frexp(t61, &b), 53));
  const int shift = b - a;  // 11 here: D = m2 2^shift < 2^64
  const u128 den = m2 << shift;
  const u128 rem = (static_cast<u128>(k) * m1) % den;
  const u128 ideal = (rem << 64) / den;  // rem < den < 2^64: no overflow
  const std::uint64_t acc = clock.raw().acc;
  const std::uint64_t diff = acc - static_cast<std::uint64_t>(ideal);  // mod 2^64
  const double drift_periods =
      static_cast<double>(std::min(diff, std::uint64_t(0) - diff)) * 0x1.0p-64;
  const double drift_bound = static_cast<double>(k) * 0x1.0p-65 + 0x1.0p-64;
  const bool fixed_ok = drift_periods <= drift_bound;

  // Coefficient drift: the variance of c around its mean, pooled over the coefficients, in the
  // first and the second half of checkpoints 41..400 (the first 40 cover the convergence). A
  // random walk grows it in proportion to time (x3 from the first half to the second); a
  // stable learning loop keeps it stationary. The 25 coefficients move together (neighbours
  // share the noise), so each checkpoint counts as about one independent value: the ratio of
  // two pooled estimates from 180 checkpoints each scatters by sqrt(2/180 + 2/180) = 0.15
  // (1 sigma) when checkpoints are independent in time (the 1e9 run: 1 500 periods apart); at
  // the sanitizer build's 2e6 samples they are 3 periods apart, about one convergence time
  // constant (factor ~0.7 per period), which widens that to ~0.2. 1.5 stays 2.5 to 3 sigma
  // above 1 and well below a random walk's 3.
  double var1 = 0, var2 = 0, mean_shift = 0, c_peak = 0;
  const std::size_t ncp = ncp_done;
  if (ncp == kCheckpoints) {
    const std::size_t from = kConverged, mid = (from + ncp) / 2;
    for (std::size_t i = 0; i < nc; ++i) {
      double m1 = 0, m2 = 0;
      for (std::size_t j = from; j < mid; ++j) m1 += c_at[j][i] / double(mid - from);
      for (std::size_t j = mid; j < ncp; ++j) m2 += c_at[j][i] / double(ncp - mid);
      const double mall = 0.5 * (m1 + m2);
      for (std::size_t j = from; j < mid; ++j) var1 += std::pow(c_at[j][i] - mall, 2);
      for (std::size_t j = mid; j < ncp; ++j) var2 += std::pow(c_at[j][i] - mall, 2);
      mean_shift = std::max(mean_shift, std::abs(m2 - m1));
      c_peak = std::max(c_peak, std::abs(mall));
    }
    var1 /= double(nc * (mid - from));
    var2 /= double(nc * (ncp - mid));
  }
  const double spread1 = std::sqrt(var1), spread2 = std::sqrt(var2);
  const double rms_first = rms_at.size() > kConverged ? rms_at[kConverged] : 0;
  const double rms_last = rms_at.empty() ? 0 : rms_at.back();
  long rss_growth = 0;
  for (long r : rss_at) rss_growth = std::max(rss_growth, r - rss_at.front());
  // Criteria: the run completes (no divergence); the rational phase exact; the fixed-point
  // phase within its bound; the pooled variance of c in the second half at most 1.5 x the
  // first (stationary: 1 within ~15 %; a random walk: 3) and the last interval's error RMS
  // within 10 % of the fifth's; memory flat: RSS growth after the first checkpoint
  // <= 256 kB (nothing is allocated in the loop; the margin is for the C library).
  row.pass = running && k == samples && phase_exact && fixed_ok && var2 <= 1.5 * var1 &&
             rms_last <= 1.1 * rms_first && rss_growth <= 256;
  row.injected = fmt(double(samples)) + " samples (" + fmt(double(samples) * kDt) +
                 " s at 100 kHz) of the SMLC under d1 + white measurement noise " + fmt(kNoiseUm) +
                 " um (std), no leakage; streamed, nothing recorded";
  row.pd = "- (no learned state to drift; its phase-free loop is the SMLC's with K_L = 0)";
  row.smlc = std::string("completed ") + fmt(double(k)) + " samples at " + fmt(rate / 1e6) +
             " M samples/s (" + fmt(wall_s) + " s); phase residue " +
             (phase_exact ? "exact" : "WRONG") + "; coefficient std " + fmt(spread1) + " -> " +
             fmt(spread2) + " A (|c| " + fmt(c_peak) + " A, mean shift " + fmt(mean_shift) +
             " A); error RMS " + fmt(rms_first) + " -> " + fmt(rms_last) + " um; RSS " +
             std::to_string(rss_start) + " kB, growth " + std::to_string(rss_growth) + " kB";
  row.criterion =
      "rational phase exact ((3k) mod 5000); fixed-point phase after change_period "
      "within k 2^-65 + 2^-64 periods of the exact phase of the given dt and T; pooled "
      "variance of c, 2nd half <= 1.5 x 1st half (checkpoints 41-400 of 400); error RMS last "
      "interval <= 1.1 x the 41st; RSS growth <= 256 kB";
  row.measured = "fixed-point phase error " + fmt(drift_periods) + " periods (bound " +
                 fmt(drift_bound) + "); c variance ratio " + fmt(var1 > 0 ? var2 / var1 : 0) +
                 "; RMS ratio " + fmt(rms_first > 0 ? rms_last / rms_first : 0) +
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
